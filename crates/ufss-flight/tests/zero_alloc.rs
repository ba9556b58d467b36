//! The flight filter's cycle allocates nothing (DESIGN.md, testing: a zero-allocation test
//! around the flight-code cycle). The crate is `no_std` without `alloc`, so this also guards
//! against a future dependency that allocates behind the API.

use ufss_flight::ud::{CovarianceFilter, ScalarUpdate, UdFilter};

#[test]
fn ud_cycle_allocates_nothing() {
    let mut f = UdFilter::<f64, 7>::from_diagonal([0.0; 7], [1.0; 7]).unwrap();
    let mut phi = [[0.0; 7]; 7];
    for (i, row) in phi.iter_mut().enumerate() {
        row[i] = 1.0;
        if i + 1 < 7 {
            row[i + 1] = 0.1;
        }
    }
    let g = [
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
    ];
    let h = [
        [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ];
    let mut out = [ScalarUpdate::default(); 3];
    let info = allocation_counter::measure(|| {
        for k in 0..100 {
            f.predict(&phi, &g, &[0.01, 0.02]).unwrap();
            f.update_vector(
                &[k as f64, 0.1, 0.2],
                &h,
                &[1.0, 0.1, 0.1],
                Some(4.0),
                &mut out,
            )
            .unwrap();
            f.markov_decay(&[5, 6], &[10.0, 20.0], &[1.0, 1.0], 1.0)
                .unwrap();
            f.update_correlated(
                &[0.0, 0.1],
                &h[..2],
                &[1.0, 0.2, 0.2, 1.0],
                None,
                &mut out[..2],
            )
            .unwrap();
        }
    });
    assert_eq!(info.count_total, 0, "the filter cycle allocated");
    assert!(f.x().iter().all(|v| v.is_finite()));
}
