//! Helpers shared by the integration tests that check the generated models: a deterministic
//! PRNG, state sampling inside the joint limits, error metrics, conversions between the
//! generated arrays and nalgebra, and a small dense solver.
#![allow(dead_code)]

use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};

use fcm_model::Chain;
use fcm_reference::RefModel;
use fcm_test_models::Real;
use nalgebra::{DMatrix, DVector};

/// Seeded test states: fcm's one generator ([`fcm_model::SplitMix64`]), one stream per
/// model.
#[derive(Clone, Debug)]
pub struct Rng(fcm_model::SplitMix64);

impl Rng {
    /// A generator seeded with `seed` mixed with the bytes of `name` (one stream per model).
    pub fn new(seed: u64, name: &str) -> Rng {
        Rng(fcm_model::SplitMix64::named(seed, name))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn unit(&mut self) -> f64 {
        self.0.unit()
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// `N` independent uniforms in `[lo, hi)`.
    pub fn array<const N: usize>(&mut self, lo: f64, hi: f64) -> [f64; N] {
        std::array::from_fn(|_| self.uniform(lo, hi))
    }

    /// Joint positions uniform inside the limits; a revolute joint whose range is wider than
    /// a full turn is sampled in `[-pi, pi]`.
    pub fn joint_positions<const N: usize>(
        &mut self,
        limits: &[[f64; 2]; N],
        revolute: &[bool; N],
    ) -> [f64; N] {
        std::array::from_fn(|i| {
            let [lo, hi] = limits[i];
            if revolute[i] && hi - lo > TAU {
                self.uniform(-PI, PI)
            } else {
                self.uniform(lo, hi)
            }
        })
    }
}

/// A random state of an `N`-joint model and a force at the tool.
#[derive(Clone, Copy, Debug)]
pub struct State<const N: usize> {
    /// Joint positions.
    pub q: [f64; N],
    /// Joint velocities.
    pub qd: [f64; N],
    /// Joint accelerations.
    pub qdd: [f64; N],
    /// Force at the tool point, base frame, N.
    pub f: [f64; 3],
}

impl<const N: usize> State<N> {
    /// q inside the limits, qd in [-2, 2], qdd in [-5, 5], f in [-800, 800] N.
    pub fn sample(rng: &mut Rng, limits: &[[f64; 2]; N], revolute: &[bool; N]) -> State<N> {
        State {
            q: rng.joint_positions(limits, revolute),
            qd: rng.array(-2.0, 2.0),
            qdd: rng.array(-5.0, 5.0),
            f: rng.array(-800.0, 800.0),
        }
    }

    /// The joint torques of forward dynamics at this state: any vector is one, and `10 qdd`
    /// (up to 50 N m) has the size of the test models' torques.
    pub fn tau(&self) -> [f64; N] {
        self.qdd.map(|x| 10.0 * x)
    }

    /// The same state with every entry rounded to `f32` (so that `f32` and `f64` evaluations
    /// see the same inputs).
    pub fn rounded_to_f32(&self) -> State<N> {
        State {
            q: self.q.map(|x| f64::from(x as f32)),
            qd: self.qd.map(|x| f64::from(x as f32)),
            qdd: self.qdd.map(|x| f64::from(x as f32)),
            f: self.f.map(|x| f64::from(x as f32)),
        }
    }
}

/// Converts an `f64` array to the generated code's scalar type.
pub fn cast<R: Real, const N: usize>(a: &[f64; N]) -> [R; N] {
    a.map(R::lit)
}

/// A vector of the generated code, as `f64`.
pub fn vec_f64<R: Real, const N: usize>(v: &[R; N]) -> Vec<f64> {
    v.iter().map(|x| x.to_f64()).collect()
}

/// A row-major matrix of the generated code, flattened row by row, as `f64`.
pub fn rows_f64<R: Real, const C: usize, const N: usize>(m: &[[R; C]; N]) -> Vec<f64> {
    m.iter().flatten().map(|x| x.to_f64()).collect()
}

/// An nalgebra matrix flattened row by row (the layout of [`rows_f64`]).
pub fn dmatrix_rows(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|r| (0..m.ncols()).map(move |c| m[(r, c)]))
        .collect()
}

/// A generated `f64` matrix as an nalgebra matrix.
pub fn to_dmatrix<const C: usize, const N: usize>(m: &[[f64; C]; N]) -> DMatrix<f64> {
    DMatrix::from_fn(N, C, |r, c| m[r][c])
}

/// Largest absolute entry (0 for an empty slice).
pub fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The relative error of a quantity: `max |generated - reference| / max |reference|` (the
/// denominator floored at 1e-300). NaN anywhere gives infinity.
pub fn rel_err(generated: &[f64], reference: &[f64]) -> f64 {
    assert_eq!(generated.len(), reference.len(), "length mismatch");
    if generated.iter().chain(reference).any(|x| !x.is_finite()) {
        return f64::INFINITY;
    }
    let diff = generated
        .iter()
        .zip(reference)
        .fold(0.0f64, |m, (g, r)| m.max((g - r).abs()));
    diff / max_abs(reference).max(1e-300)
}

/// Path of a file relative to the workspace root.
pub fn workspace_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// The chain of the generated module `name` (looked up in `fcm_test_models::MODULES`),
/// loaded from its model file.
pub fn chain(name: &str) -> Chain {
    let (_, file, _) = fcm_test_models::MODULES
        .iter()
        .find(|(module, _, _)| *module == name)
        .unwrap_or_else(|| panic!("{name} is not in fcm_test_models::MODULES"));
    let path = workspace_path(file);
    let options = fcm_model::LoadOptions {
        tip: fcm_test_models::TIPS
            .iter()
            .find(|(module, _)| *module == name)
            .map(|(_, tip)| tip.to_string()),
        ..fcm_model::LoadOptions::default()
    };
    match fcm_model::load_model_with(&path, &options) {
        Ok(model) => model.chain,
        Err(e) => panic!("cannot load {}: {e}", path.display()),
    }
}

/// The reference model of the generated module `name`.
pub fn reference(name: &str) -> RefModel {
    RefModel::new(&chain(name))
}

/// `J^T f` with an nalgebra `3 x n` Jacobian.
pub fn jacobian_transpose_times(jac: &DMatrix<f64>, f: &[f64; 3]) -> DVector<f64> {
    jac.transpose() * DVector::from_column_slice(f)
}

/// `a^T M b`.
pub fn quadratic_form<const N: usize>(a: &[f64; N], m: &[[f64; N]; N], b: &[f64; N]) -> f64 {
    (0..N)
        .map(|i| a[i] * (0..N).map(|j| m[i][j] * b[j]).sum::<f64>())
        .sum()
}

/// Bit patterns of a flattened `f64` quantity, for exact comparisons.
pub fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// One model derived one way: what the equation and code snapshots and the printed-equation
/// round trip cover.
#[derive(Clone, Debug)]
pub struct Formulation {
    /// The snapshot name: the model's, with `_recursive` for the recursive formulation of a
    /// model that `Method::Auto` derives by Lagrange.
    pub name: String,
    /// The model file.
    pub path: PathBuf,
    /// The model.
    pub model: fcm_model::Model,
    /// `Method::Lagrangian` or `Method::Recursive`.
    pub method: fcm_dynamics::Method,
}

/// Every model of the repository (`fcm_test_models::model_files`) in each formulation:
/// the one `Method::Auto` picks and, if that is Lagrange's, the recursive one too.
pub fn formulations() -> Vec<Formulation> {
    use fcm_dynamics::Method;
    let mut out = Vec::new();
    for (name, path) in fcm_test_models::model_files() {
        let model = fcm_model::load_model(&path)
            .unwrap_or_else(|e| panic!("cannot load {}: {e}", path.display()));
        let auto = Method::Auto.resolve(&model.chain);
        if auto == Method::Lagrangian {
            out.push(Formulation {
                name: name.clone(),
                path: path.clone(),
                model: model.clone(),
                method: auto,
            });
            out.push(Formulation {
                name: format!("{name}_recursive"),
                path,
                model,
                method: Method::Recursive,
            });
        } else {
            out.push(Formulation {
                name,
                path,
                model,
                method: auto,
            });
        }
    }
    out
}

/// The derivation of `f` (numeric parameters).
pub fn derivation(f: &Formulation) -> fcm_dynamics::Derivation {
    let options = fcm_dynamics::DeriveOptions {
        method: f.method,
        ..fcm_dynamics::DeriveOptions::default()
    };
    fcm_dynamics::derive(&f.model.chain, &options)
}

/// The base parameters of the reference model by least squares: `Y_B beta = Y pi` stacked
/// over random states (positions inside `limits`, clipped to a turn), with `Y` and `pi` from
/// the reference and `Y_B` its columns `columns`, the columns scaled to unit norm before
/// the SVD solve. Exact data, so the error is the round-off times the condition number.
#[allow(dead_code)]
pub fn base_parameters_by_least_squares<const N: usize>(
    r: &RefModel,
    columns: &[usize],
    limits: &[[f64; 2]; N],
) -> Vec<f64> {
    let pi = fcm_reference::standard_parameters(r);
    let mut rng = Rng::new(0xBA5E, "base parameters by least squares");
    let states = 8 * columns.len() / N.max(1) + 8;
    let mut a = DMatrix::zeros(states * N, columns.len());
    let mut b = DVector::zeros(states * N);
    for s in 0..states {
        let q: [f64; N] =
            std::array::from_fn(|i| rng.uniform(limits[i][0].max(-PI), limits[i][1].min(PI)));
        let qd: [f64; N] = rng.array(-2.0, 2.0);
        let qdd: [f64; N] = rng.array(-5.0, 5.0);
        let y = fcm_reference::regressor(r, &q, &qd, &qdd);
        let tau = &y * &pi;
        for i in 0..N {
            for (k, &c) in columns.iter().enumerate() {
                a[(s * N + i, k)] = y[(i, c)];
            }
            b[s * N + i] = tau[i];
        }
    }
    let norms: Vec<f64> = (0..columns.len())
        .map(|k| a.column(k).norm().max(f64::MIN_POSITIVE))
        .collect();
    for (k, n) in norms.iter().enumerate() {
        a.column_mut(k).scale_mut(1.0 / n);
    }
    let x = a.svd(true, true).solve(&b, 1e-14).expect("an SVD solve");
    x.iter().zip(&norms).map(|(x, n)| x / n).collect()
}

/// The number of singular values of `a` above `tol` times the largest.
pub fn numerical_rank(a: &DMatrix<f64>, tol: f64) -> usize {
    let sv = a.singular_values();
    let max = sv.iter().fold(0.0f64, |m, &x| m.max(x));
    sv.iter().filter(|&&x| x > tol * max).count()
}
