//! A bare-metal binary that calls every generated function of `fcm_runtime::model` (every
//! output of the registry, checked by tests/registry.rs), and
//! the runtime's dynamics, controllers and integrator, in `f32` and `f64`.
//!
//! * It is `#![no_std]` and links for `thumbv7em-none-eabihf` / `thumbv7m-none-eabi`, so
//!   any `std` dependency of fcm-runtime fails the build (E0463).
//! * In release builds the panic handler calls an external symbol that does not exist, so
//!   if any panic path is left after optimisation, the link fails and names
//!   `fcm_generated_code_reached_a_panic` (the `panic-never` technique).
//!
//! Inputs are read with `read_volatile` and every result is written with `write_volatile`,
//! so nothing is constant-folded or removed as dead code.
#![no_std]
#![no_main]

use core::mem::{size_of, MaybeUninit};
use core::ptr::{addr_of, addr_of_mut, read_volatile, write_volatile};

use fcm_runtime::{control, dynamics, integrate, model, Dynamics, Real};

const N: usize = model::DOF;

/// Inputs: q, qd, qdd (N each) and a tool force (3); read with `read_volatile` only.
#[no_mangle]
static mut FCM_INPUT_F64: [f64; 3 * N + 3] = [0.25; 3 * N + 3];
#[no_mangle]
static mut FCM_INPUT_F32: [f32; 3 * N + 3] = [0.25; 3 * N + 3];

/// Where every result is written with `write_volatile` (big and aligned enough for each).
#[no_mangle]
static mut FCM_OUTPUT: MaybeUninit<[f64; OUTPUT]> = MaybeUninit::uninit();

/// Scalars of the largest result: the regressor (`N x 13 N`) or `(M, C, G)`.
const OUTPUT: usize = N * model::PARAMETERS + 2 * N * N + N;

/// Reads `M` values starting at `base + offset`, volatile.
#[inline(always)]
unsafe fn input<R: Copy, const M: usize>(base: *const R, offset: usize) -> [R; M] {
    read_volatile(base.add(offset).cast::<[R; M]>())
}

/// Writes a result, volatile.
#[inline(always)]
fn sink<T: Copy>(v: T) {
    const { assert!(size_of::<T>() <= size_of::<[f64; OUTPUT]>()) };
    // SAFETY: FCM_OUTPUT is big and aligned enough for T (checked above; all results
    // are arrays of f32/f64), and this program is single-threaded.
    unsafe { write_volatile(addr_of_mut!(FCM_OUTPUT).cast::<T>(), v) }
}

/// Calls every generated function once (through [`Dynamics`], whose methods are the
/// registry's outputs, one for one) on inputs read from `base`, and the runtime's code on
/// top of the model.
#[inline(never)]
unsafe fn exercise<R: Real>(base: *const R) {
    let q: [R; N] = input(base, 0);
    let qd: [R; N] = input(base, N);
    let qdd: [R; N] = input(base, 2 * N);
    let f: [R; 3] = input(base, 3 * N);
    let forces: [[R; 3]; N] = core::array::from_fn(|k| [f[0], f[1], qdd[k]]);
    let model = &model::Model;

    sink(model.mass_matrix(&q));
    sink(model.coriolis_matrix(&q, &qd));
    sink(model.coriolis_torque(&q, &qd));
    sink(model.gravity(&q));
    sink(model.potential_energy(&q));
    sink(model.kinetic_energy(&q, &qd));
    sink(model.mass_coriolis_gravity(&q, &qd));
    sink(model.mass_matrix_and_bias(&q, &qd));
    sink(model.inverse_dynamics(&q, &qd, &qdd));
    sink(model.dtau_dq(&q, &qd, &qdd));
    sink(model.dtau_dqd(&q, &qd));
    sink(model.inverse_dynamics_derivatives(&q, &qd, &qdd));
    sink(model.forward_dynamics(&q, &qd, &qdd));
    sink(model.mass_matrix_inverse(&q));
    sink(model.forward_dynamics_derivatives(&q, &qd, &qdd));
    sink(model.tool_position(&q));
    sink(model.tool_axis(&q));
    sink(model.tool_jacobian(&q));
    sink(model.tool_jacobian_dot_qd(&q, &qd));
    sink(model.tool_force_torque(&q, &f));
    sink(model.com_force_torque(&q, &forces));
    sink(model.joint_friction(&qd));
    // the regressors' sizes depend on the model: free functions, not trait methods
    sink(model::regressor(&q, &qd, &qdd));
    sink(model::parameters::<R>());
    sink(model::base_regressor(&q, &qd, &qdd));
    sink(model::base_parameters(&model::parameters::<R>()));

    // the runtime's own code on top of the model: forward dynamics, controllers, RK4
    sink(dynamics::forward_dynamics(model, &q, &qd, &qdd));
    sink(dynamics::forward_dynamics_derivatives(model, &q, &qd, &qdd));
    let des = control::Desired { q: qdd, qd, qdd: q };
    let pd = control::PdGains { kp: qd, kd: qdd };
    sink(control::pd(&pd, &q, &qd, &des.q, &des.qd));
    let smc = control::SmcGains { lambda: qd, k: qdd, phi: q };
    let nominal = control::SmcModel { scale: f[0], known_external_torque: qdd };
    sink(control::smc(model, &smc, &nominal, &q, &qd, &des).tau);
    let mut rhs = |_t: R, x: &[R; N]| core::array::from_fn(|i| -x[i]);
    sink(integrate::rk4_step(&mut rhs, f[1], &q, f[2]));
}

/// Entry point (the default ELF entry symbol; no runtime crate needed).
#[no_mangle]
pub extern "C" fn _start() -> ! {
    // SAFETY: the input statics are valid for the reads `exercise` does (3 N + 3 values).
    unsafe {
        exercise::<f64>(addr_of!(FCM_INPUT_F64).cast::<f64>());
        exercise::<f32>(addr_of!(FCM_INPUT_F32).cast::<f32>());
    }
    loop {
        core::hint::spin_loop();
    }
}

/// The host fallback of `scripts/no-std-check.sh` links with `-nostdlib` (no libc), and
/// on hosted targets `compiler_builtins` does not provide the memory functions that LLVM
/// may call (libm's `rem_pio2_large` zeroes an array with `memset`). Bare-metal targets
/// (`target_os = "none"`) get them from `compiler_builtins`. Never run, only linked; the
/// volatile accesses keep LLVM from turning the loops back into calls to themselves.
#[cfg(not(target_os = "none"))]
mod host_mem {
    use core::ptr::{read_volatile, write_volatile};

    #[no_mangle]
    unsafe extern "C" fn memset(s: *mut u8, c: i32, n: usize) -> *mut u8 {
        for i in 0..n {
            write_volatile(s.add(i), c as u8);
        }
        s
    }

    #[no_mangle]
    unsafe extern "C" fn memcpy(d: *mut u8, s: *const u8, n: usize) -> *mut u8 {
        for i in 0..n {
            write_volatile(d.add(i), read_volatile(s.add(i)));
        }
        d
    }

    #[no_mangle]
    unsafe extern "C" fn memmove(d: *mut u8, s: *const u8, n: usize) -> *mut u8 {
        if (d as usize) < (s as usize) {
            memcpy(d, s, n)
        } else {
            for i in (0..n).rev() {
                write_volatile(d.add(i), read_volatile(s.add(i)));
            }
            d
        }
    }

    #[no_mangle]
    unsafe extern "C" fn memcmp(a: *const u8, b: *const u8, n: usize) -> i32 {
        for i in 0..n {
            let (x, y) = (read_volatile(a.add(i)), read_volatile(b.add(i)));
            if x != y {
                return i32::from(x) - i32::from(y);
            }
        }
        0
    }

    #[no_mangle]
    unsafe extern "C" fn bcmp(a: *const u8, b: *const u8, n: usize) -> i32 {
        memcmp(a, b, n)
    }
}

/// Release: no panic path may survive, or the link fails naming this symbol.
#[cfg(not(debug_assertions))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    extern "C" {
        fn fcm_generated_code_reached_a_panic() -> !;
    }
    // SAFETY: never linked; reaching this call at link time is the failure we want.
    unsafe { fcm_generated_code_reached_a_panic() }
}

/// Debug builds keep panic paths (overflow checks, bounds checks): just stop.
#[cfg(debug_assertions)]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
