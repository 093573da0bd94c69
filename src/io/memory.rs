//! How much memory this process may still use: what a run's estimate
//! ([`crate::studies::sweep::Plan`]) is checked against before it starts,
//! by the command line and the Python module alike.

use std::path::Path;

/// Address space each worker thread's allocator arena reserves (glibc
/// reserves 64 MiB per arena), which counts against an address-space limit.
const ARENA_BYTES: u64 = 64 << 20;

/// The bytes this process may still allocate: the least of the machine's
/// available memory (`MemAvailable`), the address-space limit (`ulimit -v`)
/// less what is mapped already and the worker arenas, and the cgroup's
/// limit (Slurm's `--mem`) less its usage; `None` where none can be read.
pub fn available(threads: usize) -> Option<u64> {
    let read = |p: &str| std::fs::read_to_string(Path::new(p)).ok();
    let field = |text: &str, name: &str| -> Option<u64> {
        let line = text.lines().find(|l| l.starts_with(name))?;
        line[name.len()..].split_whitespace().next()?.parse().ok()
    };
    let mut limits = Vec::new();
    if let Some(m) = read("/proc/meminfo").and_then(|t| field(&t, "MemAvailable:")) {
        limits.push(m.saturating_mul(1024));
    }
    if let Some(l) = read("/proc/self/limits").and_then(|t| field(&t, "Max address space")) {
        let mapped = read("/proc/self/status")
            .and_then(|t| field(&t, "VmSize:"))
            .map_or(0, |kb| kb.saturating_mul(1024));
        limits.push(
            l.saturating_sub(mapped)
                .saturating_sub(ARENA_BYTES * threads as u64),
        );
    }
    let cgroup = |limit: &str, usage: &str| -> Option<u64> {
        let l: u64 = read(limit)?.trim().parse().ok()?; // "max": no limit
        let u: u64 = read(usage).and_then(|t| t.trim().parse().ok()).unwrap_or(0);
        Some(l.saturating_sub(u))
    };
    // cgroup v2: this process's group is the "0::/path" line of /proc/self/cgroup.
    if let Some(path) = read("/proc/self/cgroup").and_then(|t| {
        t.lines()
            .find_map(|l| l.strip_prefix("0::").map(str::to_string))
    }) {
        let dir = format!("/sys/fs/cgroup{}", path.trim_end_matches('/'));
        if let Some(c) = cgroup(
            &format!("{dir}/memory.max"),
            &format!("{dir}/memory.current"),
        ) {
            limits.push(c);
        }
    }
    limits.into_iter().min()
}

/// Bytes as `1.5 GB`.
pub fn show_bytes(b: u64) -> String {
    let b = b as f64;
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.0} MB", (b / 1e6).max(1.0))
    }
}
