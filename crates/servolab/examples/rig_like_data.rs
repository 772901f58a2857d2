//! Writes rig-like synthetic identification data (the test support's stand-alone simulation of
//! `docs/domain.md`'s default rig: integrator, 2.5 s viscous lag, 7.5 Hz mode, Coulomb friction, 12-bit
//! D/A, integer encoder counts) as the JSON serialization of `ExperimentSet`, the format
//! `servolab identify` reads until MAT loading lands.
//!
//! `cargo run -p servolab --example rig_like_data -- [SEED] > rig_like.json`

#[path = "../tests/support/rig_like.rs"]
mod rig_like;

fn main() {
    let seed = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("the seed is a whole number"))
        .unwrap_or(1);
    let set = rig_like::rig_like_set(seed);
    println!(
        "{}",
        serde_json::to_string(&set).expect("an ExperimentSet serializes")
    );
}
