//! Shared by the spectral tuning examples.

/// CPU seconds of the calling thread (Linux `schedstat`; 0 elsewhere).
pub fn cpu_time() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    s.split_whitespace()
        .next()
        .and_then(|x| x.parse::<f64>().ok())
        .unwrap_or(0.0)
        * 1e-9
}
