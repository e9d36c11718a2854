//! The library's criterion benchmarks, one binary (one link instead of four):
//! `cargo bench -p dexspace --bench dexspace -- FILTER` runs those whose id matches the
//! regular expression FILTER (e.g. `paper-7r` for the FK ones, `dexterity_map`).
mod dexterity;
mod ik;
mod kinematics;
mod planner;

criterion::criterion_main!(kinematics::benches, ik::benches, planner::benches, dexterity::benches);
