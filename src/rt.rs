//! Real-time scheduling of the calling thread: SCHED_FIFO priority, CPU affinity and
//! `mlockall`, from `[control.realtime]`. The only module allowed `unsafe` (three libc calls,
//! each with its contract stated).
//!
//! Every request is applied independently; a refusal (usually missing privilege: no
//! `CAP_SYS_NICE` / `LimitRTPRIO=`, no `LimitMEMLOCK=`) becomes a warning and the daemon runs
//! on with normal scheduling, as on a developer machine or in CI. Called once, at the start
//! of the control thread; not real-time itself (it allocates the warnings).

#![allow(unsafe_code)]

use crate::config::RealtimeConfig;

/// What was applied and what was refused.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RealtimeOutcome {
    /// SCHED_FIFO at this priority is in effect.
    pub priority: Option<u8>,
    /// Pinned to this CPU.
    pub cpu: Option<usize>,
    /// Memory locked.
    pub memory_locked: bool,
    /// One line per refused request, naming it and the OS error.
    pub warnings: Vec<String>,
}

/// Applies `cfg` to the calling thread.
pub fn apply(cfg: &RealtimeConfig) -> RealtimeOutcome {
    let mut out = RealtimeOutcome::default();
    if let Some(p) = cfg.priority {
        let param = libc::sched_param {
            sched_priority: i32::from(p),
        };
        // SAFETY: `pthread_self()` is the calling thread, alive for the call; `param` is a
        // valid, initialised sched_param that outlives the call.
        let rc =
            unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
        if rc == 0 {
            out.priority = Some(p);
        } else {
            out.warnings.push(format!(
                "control.realtime.priority = {p}: SCHED_FIFO refused ({}); running with normal scheduling",
                std::io::Error::from_raw_os_error(rc)
            ));
        }
    }
    if let Some(cpu) = cfg.cpu {
        // SAFETY: cpu_set_t is plain data; all-zero is the empty set.
        let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        let bits = 8 * std::mem::size_of::<libc::cpu_set_t>();
        let rc = if cpu < bits {
            // SAFETY: `cpu` is below the set's capacity (checked above); `set` is valid.
            unsafe { libc::CPU_SET(cpu, &mut set) };
            // SAFETY: pid 0 = the calling thread; `set` is valid for its full size.
            unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) }
        } else {
            -1
        };
        if rc == 0 {
            out.cpu = Some(cpu);
        } else {
            out.warnings.push(format!(
                "control.realtime.cpu = {cpu}: affinity refused ({}); not pinned",
                std::io::Error::last_os_error()
            ));
        }
    }
    if cfg.lock_memory {
        // SAFETY: mlockall takes flags only and touches no memory of ours.
        let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
        if rc == 0 {
            out.memory_locked = true;
        } else {
            out.warnings.push(format!(
                "control.realtime.lock_memory: mlockall refused ({}); memory not locked",
                std::io::Error::last_os_error()
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_requested_applies_nothing() {
        assert_eq!(
            apply(&RealtimeConfig::default()),
            RealtimeOutcome::default()
        );
    }

    #[test]
    fn affinity_to_cpu_0_is_applied_or_refused_with_a_warning() {
        // Run on a helper thread so the test thread's affinity is untouched.
        let out = std::thread::Builder::new()
            .name("rt-test".into())
            .spawn(|| {
                apply(&RealtimeConfig {
                    priority: None,
                    cpu: Some(0),
                    lock_memory: false,
                })
            })
            .unwrap()
            .join()
            .unwrap();
        assert!(out.cpu == Some(0) || out.warnings.len() == 1, "{out:?}");
        let out = apply(&RealtimeConfig {
            priority: None,
            cpu: Some(100_000),
            lock_memory: false,
        });
        assert_eq!(out.cpu, None);
        assert!(out.warnings[0].starts_with("control.realtime.cpu = 100000"));
    }
}
