//! Vehicle simulation speed: simulated seconds per wall second for the UFSS 6-DOF model alone
//! (RK4 at the documented step: 0.2 s gives 1e-6 relative accuracy over one hour; 0.1 s is
//! the default with a 30x margin), one core. Results: benches/RESULTS.md, "Vehicle
//! simulation".
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use ufss_sim::vehicle::{load_vehicle, trim_level, Dynamics, Inputs, Ocean};

const SIM_S: f64 = 1000.0; // simulated seconds per iteration

fn bench(c: &mut Criterion) {
    let d = Dynamics::new(load_vehicle("ufss").unwrap(), Ocean::default()).unwrap();
    let tr = trim_level(&d, 5.0 * ufss_flight::units::KN, 30.48, 0.0).unwrap();
    // A manoeuvre, not a trim: 10 deg rudder, so every term is exercised.
    let inp = Inputs {
        fins: Inputs::mix(tr.rudder + 0.1745, tr.elevator, 0.0),
        rpm: tr.inputs.rpm,
    };
    let mut g = c.benchmark_group("vehicle_sim");
    // One "element" = one simulated second: elements/s = x real time.
    g.throughput(Throughput::Elements(SIM_S as u64));
    for step in [0.2, 0.1] {
        let steps = (SIM_S / step) as usize;
        g.bench_function(format!("ufss_6dof_rk4_{step}s"), |b| {
            b.iter(|| {
                let mut x = tr.x;
                let mut t = 0.0;
                for _ in 0..steps {
                    x = d.rk4_step(t, black_box(&x), &inp, step);
                    t += step;
                }
                black_box(x)
            })
        });
    }
    let ocean = Ocean {
        current_uniform: [0.3, 0.2, 0.0],
        ..Ocean::default()
    };
    let dc = Dynamics::new(load_vehicle("ufss").unwrap(), ocean).unwrap();
    g.bench_function("ufss_6dof_rk4_0.2s_with_current", |b| {
        b.iter(|| {
            let mut x = tr.x;
            let mut t = 0.0;
            for _ in 0..(SIM_S / 0.2) as usize {
                x = dc.rk4_step(t, black_box(&x), &inp, 0.2);
                t += 0.2;
            }
            black_box(x)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
