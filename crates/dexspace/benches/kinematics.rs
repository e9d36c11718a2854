//! FK and FK+Jacobian of the paper's arm (issue #2 target: ≤ 0.3 µs per FK).
use criterion::{Criterion, criterion_group};
use dexspace::kinematics::{Data, forward_kinematics, forward_kinematics_with_jacobian, tool_pose};
use dexspace::model::builtin::paper_7r;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let model = paper_7r();
    let q: Vec<f64> = [10.0f64, 110.0, 30.0, 40.0, 50.0, 150.0, 70.0]
        .iter()
        .map(|v| v.to_radians())
        .collect();
    // Correctness while timing: the check value.
    let p = tool_pose(&model, &q).translation.vector;
    assert!((p - nalgebra::Vector3::new(1.164517, -8.129561, 7.232651)).norm() < 2e-6);
    let mut data = Data::new(&model);
    c.bench_function("paper-7r tool_pose", |b| {
        b.iter(|| tool_pose(black_box(&model), black_box(&q)))
    });
    c.bench_function("paper-7r fk (all frames)", |b| {
        b.iter(|| forward_kinematics(black_box(&model), &mut data, black_box(&q)))
    });
    c.bench_function("paper-7r fk+jacobian", |b| {
        b.iter(|| forward_kinematics_with_jacobian(black_box(&model), &mut data, black_box(&q)))
    });
}

criterion_group!(benches, bench);
