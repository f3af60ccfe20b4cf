//! pinocchio, an independent rigid-body library, recomputes the learner's reports: the
//! default `learner learn` table's whole walk and the nominal stride, both at 1 kHz, from the
//! URDF `learner export-urdf` writes (`tools/scripts/pinocchio_check.py` says what it checks:
//! the root foot flat and at rest, the centre of mass, the ZMP two ways, the foot reactions
//! balancing the motion and every joint torque, to round-off).
//!
//! Needs python3 with the PyPI package `pin` (pinocchio), or `REGAIT_PYTHON` naming such an
//! interpreter: `cargo test -p learner --test pinocchio -- --ignored --nocapture`. CI runs it
//! through `.ci/checks/pinocchio.sh`, which installs the package in a virtual environment.

use std::path::Path;
use std::process::Command;

fn learner(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_learner"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "learner {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
#[ignore = "needs python3 with pinocchio (PyPI package `pin`)"]
fn pinocchio_recomputes_the_walk_and_stride_reports() {
    let python = std::env::var("REGAIT_PYTHON").unwrap_or_else(|_| "python3".into());
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tools/scripts/pinocchio_check.py"
    );
    let dir = std::env::temp_dir().join(format!("regait-pinocchio-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (urdf, stride, walk, run) = (
        dir.join("re.urdf"),
        dir.join("stride.csv"),
        dir.join("walk.csv"),
        dir.join("learn"),
    );
    learner(&["export-urdf", "-o", path(&urdf)]);
    learner(&["report", "--rate", "1000", "--csv", path(&stride)]);
    learner(&["learn", "--output", path(&run)]);
    let table = run.join("gait_table.postcard");
    learner(&[
        "report",
        "--table",
        path(&table),
        "--walk",
        "--rate",
        "1000",
        "--csv",
        path(&walk),
    ]);
    let out = Command::new(&python)
        .args([script, path(&urdf), path(&walk), path(&stride)])
        .output()
        .unwrap();
    print!("{}", String::from_utf8_lossy(&out.stdout));
    assert!(
        out.status.success(),
        "pinocchio disagrees with the report (or could not run):\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
