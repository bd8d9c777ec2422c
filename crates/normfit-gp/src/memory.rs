//! The machine's memory, for the population-size bound ([`super::params::MAX_POPULATION_BYTES`]):
//! the one place the engine reads the operating system.

/// The memory available to this process: `MemAvailable` of `/proc/meminfo` where there is one.
pub fn available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}
