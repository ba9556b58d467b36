//! Comparing gain vectors in the flight tests.

/// The relative Euclidean distance `|a - b| / |b|` of gain vector `a` from `b`.
pub fn relative_distance(a: &[f64], b: &[f64]) -> f64 {
    let d = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    d / b.iter().map(|y| y * y).sum::<f64>().sqrt()
}
