//! What a run of N particles holds in memory, weighed against the machine before anything
//! of that size is allocated: a particle count the machine cannot hold is refused with both
//! figures, instead of the process aborting on a failed allocation part-way through building
//! a body.

use sysinfo::{MemoryRefreshKind, RefreshKind, System};

/// Peak resident memory of a run per particle (bytes): 5.4 GB at 1e7 particles built, one
/// step, two snapshots and a checkpoint (`bash examples/cost/run.sh`,
/// `results/memory_1e7.md`), 3.50 GB at 6.4e6 with ISPH (README, Performance).
pub const PEAK_BYTES_PER_PARTICLE: f64 = 550.0;

/// This machine's physical memory (bytes), or `None` where the system does not say.
fn physical_memory_bytes() -> Option<u64> {
    let system = System::new_with_specifics(
        RefreshKind::nothing().with_memory(MemoryRefreshKind::nothing().with_ram()),
    );
    Some(system.total_memory()).filter(|&b| b > 0)
}

/// Refuses `particles` (of `what`: a body, a scene) whose run would need more than this
/// machine's physical memory at [`PEAK_BYTES_PER_PARTICLE`].
pub fn check_fits(particles: f64, what: &str) -> Result<(), String> {
    let Some(machine) = physical_memory_bytes() else {
        return Ok(());
    };
    refuse_beyond(particles, machine as f64, what)
}

fn refuse_beyond(particles: f64, machine_bytes: f64, what: &str) -> Result<(), String> {
    let needed = particles * PEAK_BYTES_PER_PARTICLE;
    if needed <= machine_bytes {
        return Ok(());
    }
    Err(format!(
        "{what}: {particles:.3e} particles need about {:.1} GB ({PEAK_BYTES_PER_PARTICLE} bytes each at a run's peak), more than this machine's {:.1} GB of memory",
        needed / 1e9,
        machine_bytes / 1e9
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_count_beyond_the_machine_is_refused_with_both_figures() {
        let machine = 16e9;
        let fits = machine / PEAK_BYTES_PER_PARTICLE;
        assert!(refuse_beyond(0.99 * fits, machine, "body 'p'").is_ok());
        let e = refuse_beyond(1.01 * fits, machine, "body 'p'").unwrap_err();
        assert!(e.starts_with("body 'p': 2.938e7 particles"), "{e}");
        assert!(e.contains("16.0 GB of memory"), "{e}");
    }

    #[test]
    fn this_machine_reports_its_memory() {
        let bytes = physical_memory_bytes().expect("Linux reports its memory");
        assert!(bytes > 1 << 28, "{bytes} bytes");
        assert!(check_fits(1e14, "body 'p'").is_err());
    }
}
