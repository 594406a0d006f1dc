//! What a process reads of itself: its resident memory, for the floods'
//! tests and the benchmarks that show a peer cannot make it grow.

/// This process's resident set (bytes), from `/proc/self/status`; 0 where
/// there is no such file.
pub fn rss() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmRSS:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        })
        .map_or(0, |kb| kb * 1024)
}
