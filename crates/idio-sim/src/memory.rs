//! How much memory this process can still allocate, for refusing a request whose estimate is
//! larger before anything is built (a vector env of a million robots, say): the smaller of
//! the system's available memory and the room left under the address-space limit. Linux
//! answers through `/proc`; elsewhere nothing is known and no request is refused for it.

use std::fs;

/// Bytes the process can still allocate, or `None` when the system does not say.
pub fn available() -> Option<u64> {
    let system = fs::read_to_string("/proc/meminfo").ok().and_then(|t| mem_available(&t));
    let room = match (
        fs::read_to_string("/proc/self/limits").ok().and_then(|t| address_space_limit(&t)),
        fs::read_to_string("/proc/self/statm").ok().and_then(|t| mapped_bytes(&t)),
    ) {
        (Some(limit), Some(used)) => Some(limit.saturating_sub(used)),
        _ => None,
    };
    match (system, room) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// `MemAvailable` of `/proc/meminfo`, in bytes.
fn mem_available(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// The soft "Max address space" of `/proc/self/limits`, in bytes (`None` when unlimited).
fn address_space_limit(limits: &str) -> Option<u64> {
    let line = limits.lines().find(|l| l.starts_with("Max address space"))?;
    line["Max address space".len()..].split_whitespace().next()?.parse().ok()
}

/// The process's mapped size (the first field of `/proc/self/statm`, in pages), in bytes.
fn mapped_bytes(statm: &str) -> Option<u64> {
    let pages: u64 = statm.split_whitespace().next()?.parse().ok()?;
    pages.checked_mul(4096)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_proc_files() {
        let meminfo = "MemTotal:       24000000 kB\nMemFree:  100 kB\nMemAvailable:   2000 kB\n";
        assert_eq!(mem_available(meminfo), Some(2000 * 1024));
        assert_eq!(mem_available("MemTotal: 1 kB\n"), None);
        let limits = "Limit                     Soft Limit           Hard Limit           Units\n\
                      Max address space         4096000000           unlimited            bytes\n";
        assert_eq!(address_space_limit(limits), Some(4_096_000_000));
        let unlimited = "Max address space         unlimited            unlimited            bytes\n";
        assert_eq!(address_space_limit(unlimited), None);
        assert_eq!(mapped_bytes("1000 200 30 4 0 5 0\n"), Some(4_096_000));
    }

    #[test]
    fn this_machine_says() {
        // Linux, where the tests run, always answers.
        assert!(available().is_some_and(|b| b > 0));
    }
}
