//! Prints the cannon's derived equations (a quick look; the CLI does this properly).
use fcm_codegen::generate::{generate, ModuleInfo};
use fcm_symbolic::*;

fn n(s: &str) -> Number {
    Number::parse_decimal(s).unwrap()
}

fn main() {
    let z = Number::ZERO;
    let chain = Chain {
        name: "fcm".into(),
        convention: Convention::Standard,
        joints: vec![
            Joint {
                name: "yaw".into(),
                kind: JointKind::Revolute,
                a: n("0.1"),
                alpha: Angle::Degrees(Number::int(90)),
                d: n("0.28281"),
                theta: Angle::ZERO,
                limits: [0.0, 6.28],
            },
            Joint {
                name: "pitch".into(),
                kind: JointKind::Revolute,
                a: n("0.27556"),
                alpha: Angle::ZERO,
                d: z,
                theta: Angle::ZERO,
                limits: [-0.17, 3.2],
            },
        ],
        links: vec![
            Link {
                name: "l1".into(),
                mass: n("7.55"),
                com: [z, n("-0.141405"), z],
                inertia: [[n("0.050"), z, z], [z, n("0.045"), z], [z, z, n("0.045")]],
            },
            Link {
                name: "l2".into(),
                mass: n("4.06"),
                com: [n("-0.13778"), z, z],
                inertia: [[n("0.026"), z, z], [z, n("0.015"), z], [z, z, n("0.015")]],
            },
        ],
        gravity: [z, z, n("-9.81")],
        tool: Tool {
            link: 1,
            point: [z, z, z],
            axis: [Number::ONE, z, z],
        },
    };
    let d = derive(&chain, &DeriveOptions::default());
    let info = ModuleInfo {
        source: "fcm.toml".into(),
        model_name: "fcm".into(),
        joint_names: vec!["yaw".into(), "pitch".into()],
        joint_limits: vec![[0.0, 6.28], [-0.17, 3.2]],
        revolute: vec![true, true],
        constants: vec![],
    };
    let t = std::time::Instant::now();
    let g = generate(&d, &info);
    eprintln!("{:?}", t.elapsed());
    print!("{}", g.code);
}
