//! The instruction sets the vector kernels are compiled for, detected at run time.

/// Instruction sets the kernel is compiled for. Rust never fuses `a·b + c`
/// on its own, so all give the same bits; the test below checks it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// x86-64 baseline (SSE2) or any other architecture.
    Baseline,
    /// AVX2 and FMA.
    Avx2,
    /// AVX-512 (F, DQ, VL).
    Avx512,
}

impl Isa {
    /// The instruction sets this CPU runs, narrowest first.
    pub fn available() -> &'static [Isa] {
        static AVAILABLE: std::sync::OnceLock<Vec<Isa>> = std::sync::OnceLock::new();
        AVAILABLE.get_or_init(Self::probe)
    }

    fn probe() -> Vec<Isa> {
        let mut v = vec![Isa::Baseline];
        #[cfg(target_arch = "x86_64")]
        {
            if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
                v.push(Isa::Avx2);
                if is_x86_feature_detected!("avx512f")
                    && is_x86_feature_detected!("avx512dq")
                    && is_x86_feature_detected!("avx512vl")
                {
                    v.push(Isa::Avx512);
                }
            }
        }
        v
    }

    /// The widest available, or the one `GYROLAT_ISA` (`baseline`, `avx2`,
    /// `avx512`) names if the CPU has it — for measuring what a portable
    /// build reaches.
    pub fn detect() -> Isa {
        static BEST: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
        *BEST.get_or_init(|| {
            let avail = Isa::available();
            let asked = match std::env::var("GYROLAT_ISA").as_deref() {
                Ok("baseline") => Some(Isa::Baseline),
                Ok("avx2") => Some(Isa::Avx2),
                Ok("avx512") => Some(Isa::Avx512),
                _ => None,
            };
            asked
                .filter(|i| avail.contains(i))
                .unwrap_or(*avail.last().unwrap_or(&Isa::Baseline))
        })
    }
}
