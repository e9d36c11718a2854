//! Building the paper's dexterity map (issue "Dexterity space"): joint 6 of the
//! paper's 7R arm locked at 149°, 1 m cubes, the Δ = 72° Euler grid (125 attitudes),
//! 200 000 Monte Carlo samples (the CLI's default), fast mode, all threads.
//!
//! One build takes seconds, so the group runs the minimum of 10 samples of one
//! build each. Correctness is checked while timing: every build must give a few
//! thousand workspace cubes and a plausible mean dexterity, so a faster builder
//! that loses attitudes cannot pass unnoticed. The false-negative rate itself is
//! measured by `dexspace bench map` (the audit), not here.
use criterion::{Criterion, SamplingMode, criterion_group};
use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::{self, MapEffort, MapSettings, NoProgress};
use dexspace::fault::lock_one;
use dexspace::model::builtin::paper_7r;
use std::hint::black_box;
use std::time::Duration;

/// Workspace cubes expected of the paper map at l = 1 m (about 6 400 for seed 1).
const CUBES: std::ops::RangeInclusive<usize> = 1_000..=9_999;
/// Plausible mean dexterity (about 0.41 for seed 1).
const MEAN_DEXTERITY: std::ops::RangeInclusive<f64> = 0.3..=0.6;

fn paper_map(c: &mut Criterion) {
    let arm = lock_one(&paper_7r(), 5, 149f64.to_radians()).expect("joint 6 locks");
    let settings = MapSettings {
        voxel: dexspace::grid::VoxelSize::new(1.0).unwrap(),
        attitudes: AttitudeSet::euler_grid(72.0).expect("72 divides 360"),
        samples: 200_000,
        workspace: dexspace::dexterity::WorkspaceMode::Sampled,
        seed: 1,
        effort: MapEffort::Fast,
        ik: MapSettings::default_ik(),
        method: dexspace::ik::IkMethod::Numeric,
        collision: None,
    };
    let mut group = c.benchmark_group("dexterity_map");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(1));
    group.measurement_time(Duration::from_secs(1));
    group.bench_function("paper_7r_lock6_149_l1_step72", |b| {
        b.iter(|| {
            let map = dexterity::build(black_box(&arm), black_box(&settings), &NoProgress).expect("valid settings");
            let (cubes, mean) = (map.len(), map.mean_dexterity());
            assert!(CUBES.contains(&cubes), "{cubes} workspace cubes");
            assert!(MEAN_DEXTERITY.contains(&mean), "mean dexterity {mean}");
            map
        })
    });
    group.finish();
}

// No plots: criterion's plotting needs system fonts, which a CI machine may lack.
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = paper_map
}
