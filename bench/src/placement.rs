//! Thread placement: pinning the measuring process and its peer to one core each.

use crate::BenchError;

pub use temper_runtime::placement::allowed_cpus;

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
    temper_runtime::placement::cpu_set(&[cpu])
        .map_err(|c| BenchError::Option(format!("cpu {c} is out of range")))
}

/// Pins the calling thread (and the threads it starts afterwards) to `cpu`.
pub fn pin_current(cpu: usize) -> Result<(), BenchError> {
    temper_runtime::placement::apply(&cpu_set(cpu)?).map_err(|source| BenchError::Io {
        what: format!("pinning to cpu {cpu}"),
        source,
    })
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
