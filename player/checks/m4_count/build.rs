//! Copies the memory map for `cortex-m-rt`, and writes the two tables `src/main.rs` plays
//! (`include_bytes!`): the player bench's 23-joint table (player/benches/tick.rs), built with
//! the one test-table builder, `shared::testing`, on AX-12A (zero 512) and XL430-W250 (zero
//! 2048) servos. `M4_COUNT_SAMPLES` (default 40) sets its stride's sample count, to show that
//! the per-tick count does not depend on it.

use std::{env, fs, path::PathBuf};

use shared::testing::bench_table_with_samples;
use shared::ServoModel;

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR"));
    fs::copy("memory.x", out.join("memory.x")).expect("memory.x");
    let samples = env::var("M4_COUNT_SAMPLES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(40);
    let table = |model, zero| bench_table_with_samples(model, zero, samples);
    fs::write(out.join("bench_ax12a.table"), table(ServoModel::Ax12a, 512)).expect("table");
    fs::write(out.join("bench_xl430.table"), table(ServoModel::Xl430W250, 2048)).expect("table");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-env-changed=M4_COUNT_SAMPLES");
}
