//! Compiles every model the integration tests check into `OUT_DIR/<name>.rs`, and writes
//! `OUT_DIR/modules.rs`: which model file (absolute path) each module was compiled from.
//!
//! The user's model (modules `fcm` and `fcm_recursive`) is `models/fcm.toml`, or the file
//! named by `FCM_MODEL` (relative paths from the workspace root), as for fcm-runtime's build
//! script, so that `FCM_MODEL=... cargo test` checks one model throughout.

use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    let workspace = root.join("../..");
    println!("cargo:rerun-if-env-changed=FCM_MODEL");
    let user = match std::env::var_os("FCM_MODEL") {
        Some(p) => workspace.join(PathBuf::from(p)),
        None => workspace.join("models/fcm.toml"),
    };
    use fcm_dynamics::Method::{Auto, Recursive};
    let urdf = workspace.join("tests/fixtures/urdf");
    // URDF models: module, file, the tip link of the chain (as the Pinocchio fixtures take it)
    let urdfs = [
        ("ur5", urdf.join("ur5_robot.urdf"), "tool0"),
        ("mixed", urdf.join("mixed.urdf"), "tool_tip"),
    ];
    let mut models = vec![
        ("fcm", user.clone(), Auto),
        (
            "rrr_modified",
            workspace.join("tests/models/rrr_modified.toml"),
            Auto,
        ),
        (
            "stanford_like",
            workspace.join("tests/models/stanford_like.toml"),
            Auto,
        ),
        ("puma560", workspace.join("models/puma560.toml"), Auto),
        // drive trains: the armature on M's diagonal
        ("drives", workspace.join("tests/models/drives.toml"), Auto),
        ("panda", workspace.join("models/panda.toml"), Auto),
        // the recursive formulation on the short chains too (Auto picks Lagrangian there)
        ("fcm_recursive", user, Recursive),
        (
            "rrr_modified_recursive",
            workspace.join("tests/models/rrr_modified.toml"),
            Recursive,
        ),
        (
            "stanford_like_recursive",
            workspace.join("tests/models/stanford_like.toml"),
            Recursive,
        ),
        // the paper's model, frozen: for the tests of the paper's numbers
        (
            "fcm_paper",
            workspace.join("tests/models/fcm_paper.toml"),
            Auto,
        ),
    ];
    models.extend(
        urdfs
            .iter()
            .map(|(name, path, _)| (*name, path.clone(), Auto)),
    );
    let tip = |name: &str| urdfs.iter().find(|u| u.0 == name).map(|u| u.2);
    let mut table = String::from(
        "/// Every generated module: `(module, model file it was compiled from, recursive)`.\n\
         pub const MODULES: [(&str, &str, bool); 12] = [\n",
    );
    for (name, path, method) in &models {
        let path = path.canonicalize().unwrap_or_else(|_| path.clone());
        println!("cargo:rerun-if-changed={}", path.display());
        let mut config = fcm_codegen::Config::new();
        if let Some(t) = tip(name) {
            config = config.tip(t);
        }
        let result = config
            .model(&path)
            .method(*method)
            // the test models' accepted oddities (the PUMA's massless link) are known
            .cargo_warnings(false)
            .file_name(&format!("{name}.rs"))
            .compile();
        if let Err(e) = result {
            eprintln!("{e}");
            std::process::exit(1);
        }
        write(&format!("{name}_outputs.rs"), &dispatcher());
        table.push_str(&format!(
            "    ({name:?}, {:?}, {}),\n",
            path.display().to_string(),
            matches!(method, Recursive)
        ));
    }
    table.push_str("];\n");
    table.push_str(
        "/// The tip link of each URDF module's chain: `(module, tip)`.\n\
         pub const TIPS: [(&str, &str); 2] = [\n",
    );
    for (name, _, t) in &urdfs {
        table.push_str(&format!("    ({name:?}, {t:?}),\n"));
    }
    table.push_str("];\n");
    write("modules.rs", &table);
}

fn write(file: &str, text: &str) {
    let out = PathBuf::from(std::env::var_os("OUT_DIR").unwrap_or_default());
    if let Err(e) = std::fs::write(out.join(file), text) {
        eprintln!("cannot write {file}: {e}");
        std::process::exit(1);
    }
}

/// `evaluate(name, ...)`: every output of the registry by name, so that the tests iterate
/// over the registry instead of listing the generated functions by hand.
fn dispatcher() -> String {
    let mut arms = String::new();
    for o in fcm_dynamics::OUTPUTS {
        let args: Vec<&str> = o
            .inputs
            .iter()
            .map(|i| match i {
                fcm_dynamics::Input::Q => "q",
                fcm_dynamics::Input::Qd => "qd",
                fcm_dynamics::Input::Qdd => "qdd",
                fcm_dynamics::Input::Tau => "tau",
                fcm_dynamics::Input::ToolForce => "f",
                fcm_dynamics::Input::LinkForces => "forces",
                // the model's own standard parameters
                fcm_dynamics::Input::Parameters => "&parameters::<R>()",
            })
            .collect();
        let parts = if o.result.len() == 1 {
            "vec![r.flat()]".to_string()
        } else {
            let p: Vec<String> = (0..o.result.len())
                .map(|k| format!("r.{k}.flat()"))
                .collect();
            format!("vec![{}]", p.join(", "))
        };
        arms.push_str(&format!(
            "        {:?} => {{\n            let r = {}::<R>({});\n            {parts}\n        }}\n",
            o.name,
            o.name,
            args.join(", ")
        ));
    }
    format!(
        "/// The output `name` of the registry at a state, each part of its result flattened\n\
         /// row-major to `f64`; `None` for a name the registry does not have.\n\
         #[allow(clippy::too_many_arguments)]\n\
         pub fn evaluate<R: crate::Real + crate::Flat>(\n    name: &str,\n    q: &[R; DOF],\n    qd: &[R; DOF],\n    \
         qdd: &[R; DOF],\n    tau: &[R; DOF],\n    f: &[R; 3],\n    forces: &[[R; 3]; DOF],\n) -> Option<Vec<Vec<f64>>> {{\n    \
         use crate::Flat as _;\n    let _ = (q, qd, qdd, tau, f, forces);\n    Some(match name {{\n{arms}        _ => return None,\n    }})\n}}\n"
    )
}
