//! Flush subnormal numbers to zero while the stepping kernel runs.
//!
//! Filter states that decay toward zero (the speed filter at standstill, a current loop with
//! a zero command, a damped mode after the excitation stops) become subnormal within a
//! fraction of a second, and every x86 operation on a subnormal costs about a hundred cycles:
//! a run at standstill slowed down fourfold. Values below 2.2e-308 are physically zero here.
//! The guard sets FTZ and DAZ in MXCSR and restores the caller's mode when dropped, so Python
//! code (progress callbacks) never runs with it.

pub struct FlushToZero {
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

#[cfg(target_arch = "x86_64")]
const FTZ_DAZ: u32 = (1 << 15) | (1 << 6);

#[cfg(target_arch = "x86_64")]
fn read_mxcsr() -> u32 {
    let mut value: u32 = 0;
    // SAFETY: stmxcsr stores the 32-bit SSE control/status register at a valid address.
    unsafe {
        core::arch::asm!("stmxcsr [{}]", in(reg) &mut value, options(nostack, preserves_flags));
    }
    value
}

#[cfg(target_arch = "x86_64")]
fn write_mxcsr(value: u32) {
    // SAFETY: ldmxcsr loads a valid MXCSR value (one read before, with mode bits set).
    unsafe {
        core::arch::asm!(
            "ldmxcsr [{}]",
            in(reg) &value,
            options(nostack, readonly, preserves_flags)
        );
    }
}

impl FlushToZero {
    pub fn enable() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            let saved = read_mxcsr();
            write_mxcsr(saved | FTZ_DAZ);
            FlushToZero { saved }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            FlushToZero {}
        }
    }
}

impl Drop for FlushToZero {
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        write_mxcsr(self.saved);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subnormals_flush_inside_and_survive_outside() {
        let tiny = std::hint::black_box(f64::MIN_POSITIVE);
        let half = std::hint::black_box(0.5);
        assert!((tiny * half) > 0.0, "subnormal arithmetic before the guard");
        {
            let _guard = FlushToZero::enable();
            let flushed = std::hint::black_box(tiny) * std::hint::black_box(half);
            #[cfg(target_arch = "x86_64")]
            assert_eq!(flushed, 0.0);
            let _ = flushed;
        }
        assert!((tiny * half) > 0.0, "mode restored after the guard");
    }
}
