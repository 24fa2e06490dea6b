//! Where processes run: the CPUs this process may use, and affinity sets of given CPUs, for
//! the orchestrator's `[[rigs]] cpus` and the bench's `--pin`.

/// The CPUs this process may run on (its affinity mask), in order.
pub fn allowed_cpus() -> Vec<usize> {
    // SAFETY: `set` is a plain bit set that sched_getaffinity fills; its size is passed.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: pid 0 is this thread; `set` is valid for its size.
    if unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) } != 0
    {
        return Vec::new();
    }
    (0..libc::CPU_SETSIZE as usize)
        // SAFETY: `cpu` is below CPU_SETSIZE, the set's capacity.
        .filter(|&cpu| unsafe { libc::CPU_ISSET(cpu, &set) })
        .collect()
}

/// The affinity set of `cpus`, or the first one beyond what a set holds. It is not checked
/// against this process's own mask: a pinned process may place a child on another CPU.
pub fn cpu_set(cpus: &[usize]) -> Result<libc::cpu_set_t, usize> {
    // SAFETY: an all-zero cpu_set_t is the empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    for &cpu in cpus {
        if cpu >= libc::CPU_SETSIZE as usize {
            return Err(cpu);
        }
        // SAFETY: `cpu` is below CPU_SETSIZE (checked above).
        unsafe { libc::CPU_SET(cpu, &mut set) };
    }
    Ok(set)
}

/// Applies `set` to the calling thread (and what it starts or execs afterwards). Only calls
/// sched_setaffinity(2), so it is safe between fork and exec.
pub fn apply(set: &libc::cpu_set_t) -> std::io::Result<()> {
    // SAFETY: pid 0 is this thread; `set` is a valid, initialised set of the given size.
    if unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), set) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_holds_its_cpus_and_refuses_one_beyond_its_size() {
        let first = *allowed_cpus().first().expect("some cpu");
        let set = cpu_set(&[first]).unwrap();
        // SAFETY: `first` is below CPU_SETSIZE (it came from the affinity mask).
        assert!(unsafe { libc::CPU_ISSET(first, &set) });
        let beyond = libc::CPU_SETSIZE as usize;
        assert_eq!(cpu_set(&[first, beyond]).map(|_| ()), Err(beyond));
    }
}
