//! Thread placement: pinning the measuring process and its peer to one core each.

use crate::BenchError;

/// The CPUs this process may run on (from its affinity mask), in order.
pub fn allowed_cpus() -> Vec<usize> {
    // SAFETY: `set` is a plain bit set that sched_getaffinity fills; its size is passed.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    let size = std::mem::size_of::<libc::cpu_set_t>();
    // SAFETY: pid 0 is this thread; `set` is valid for `size` bytes.
    if unsafe { libc::sched_getaffinity(0, size, &mut set) } != 0 {
        return Vec::new();
    }
    (0..libc::CPU_SETSIZE as usize)
        // SAFETY: `cpu` is below CPU_SETSIZE, the set's capacity.
        .filter(|&cpu| unsafe { libc::CPU_ISSET(cpu, &set) })
        .collect()
}

/// The CPUs for the measuring process and its peer: the first two allowed ones, or `None`
/// when fewer than two are allowed.
pub fn pair_cpus(allowed: &[usize]) -> Option<(usize, usize)> {
    match allowed {
        [a, b, ..] => Some((*a, *b)),
        _ => None,
    }
}

/// The set holding just `cpu`.
pub fn cpu_set(cpu: usize) -> Result<libc::cpu_set_t, BenchError> {
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(BenchError::Option(format!("cpu {cpu} is out of range")));
    }
    // SAFETY: an all-zero cpu_set_t is the empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `cpu` is below CPU_SETSIZE (checked above).
    unsafe { libc::CPU_SET(cpu, &mut set) };
    Ok(set)
}

/// Pins the calling thread (and the threads it starts afterwards) to `cpu`.
pub fn pin_current(cpu: usize) -> Result<(), BenchError> {
    let set = cpu_set(cpu)?;
    // SAFETY: pid 0 is this thread; `set` is a valid, initialised set of the given size.
    let rc = unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) };
    if rc != 0 {
        return Err(BenchError::Io {
            what: format!("pinning to cpu {cpu}"),
            source: std::io::Error::last_os_error(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pair_needs_two_cpus() {
        assert_eq!(pair_cpus(&[3, 5, 7]), Some((3, 5)));
        assert_eq!(pair_cpus(&[0]), None);
        assert_eq!(pair_cpus(&[]), None);
    }
}
