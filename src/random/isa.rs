//! The code paths of the vector kernels, and the proof that this CPU runs one.
//!
//! An [`Isa`] is a token in the manner of memchr's `One::new() ->
//! Option<One>`: [`Isa::new`] makes one only if the CPU has the instruction
//! set, [`Isa::new_unchecked`] is `unsafe`, so code holding an `Isa` may
//! run its instructions without checking again. Besides the instruction
//! set it names how the AVX-512 ziggurat pass reads its table ([`Lookup`]),
//! a choice of speed only: every path gives the same bits, and the tests
//! run every path this CPU has ([`Isa::available`]).

use std::sync::OnceLock;

/// Instruction sets the kernels are compiled for. Rust never fuses `a·b + c`
/// on its own, so all give the same bits; the tests check it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum InstructionSet {
    /// x86-64 baseline (SSE2) or any other architecture.
    Baseline,
    /// AVX2 and FMA.
    Avx2,
    /// AVX-512 (F, DQ, VL).
    Avx512,
}

/// How the AVX-512 ziggurat pass reads each candidate's table entry: one
/// `vgatherqpd` for eight, or eight scalar loads. Which is faster depends on
/// the CPU (on AMD Zen 4 a 512-bit gather costs about as much as the rest
/// of the candidate; on Intel Sapphire Rapids it is cheap), so
/// the kernels' path ([`Isa::choose`]) takes the one measured faster; the
/// bits are the same.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Lookup {
    /// One 512-bit gather per eight candidates.
    Gather,
    /// Eight scalar loads, assembled into a vector by inserts.
    Loads,
}

/// A code path of the kernels that this CPU runs: an instruction set and,
/// on AVX-512, a [`Lookup`]. Only [`Isa::new`] (which checks the CPU) and
/// the `unsafe` [`Isa::new_unchecked`] make one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Isa {
    set: InstructionSet,
    lookup: Lookup,
}

impl Isa {
    /// The baseline, which every CPU runs.
    pub const BASELINE: Isa = Isa {
        set: InstructionSet::Baseline,
        lookup: Lookup::Loads,
    };

    /// `set` with `lookup` if this CPU runs `set`. The lookup matters only
    /// on AVX-512; the other sets read the table by index (it is kept as
    /// [`Lookup::Loads`]).
    pub fn new(set: InstructionSet, lookup: Lookup) -> Option<Isa> {
        has(set).then(|| {
            // SAFETY: `has` just checked that the CPU runs `set`.
            unsafe { Self::new_unchecked(set, lookup) }
        })
    }

    /// [`Self::new`] without the check.
    ///
    /// # Safety
    /// The CPU must run `set`: holders of an `Isa` execute its instructions.
    pub unsafe fn new_unchecked(set: InstructionSet, lookup: Lookup) -> Isa {
        let lookup = if set == InstructionSet::Avx512 {
            lookup
        } else {
            Lookup::Loads
        };
        Isa { set, lookup }
    }

    /// The instruction set.
    pub fn set(self) -> InstructionSet {
        self.set
    }

    /// The table lookup of the AVX-512 ziggurat pass.
    pub fn lookup(self) -> Lookup {
        self.lookup
    }

    /// A short name: `baseline`, `avx2`, `avx512-gather`, `avx512-loads`
    /// (what `GYROLAT_ISA` takes).
    pub fn name(self) -> &'static str {
        match (self.set, self.lookup) {
            (InstructionSet::Baseline, _) => "baseline",
            (InstructionSet::Avx2, _) => "avx2",
            (InstructionSet::Avx512, Lookup::Gather) => "avx512-gather",
            (InstructionSet::Avx512, Lookup::Loads) => "avx512-loads",
        }
    }

    /// Every path this CPU runs, narrowest first (both lookups on AVX-512).
    pub fn available() -> &'static [Isa] {
        static AVAILABLE: OnceLock<Vec<Isa>> = OnceLock::new();
        AVAILABLE.get_or_init(|| {
            use InstructionSet::*;
            [
                (Baseline, Lookup::Loads),
                (Avx2, Lookup::Loads),
                (Avx512, Lookup::Gather),
                (Avx512, Lookup::Loads),
            ]
            .into_iter()
            .filter_map(|(s, l)| Isa::new(s, l))
            .collect()
        })
    }

    /// The path the kernels take, with `faster` telling which AVX-512
    /// lookup is faster on this CPU (its caller measures it, once a
    /// process): the one `GYROLAT_ISA` names ([`Self::name`], or `avx512`
    /// for AVX-512 with the faster lookup) if the CPU runs it — for
    /// measuring what a portable build reaches — else the widest
    /// instruction set with the faster lookup.
    pub fn choose(faster: impl Fn(Isa) -> Lookup) -> Isa {
        let asked = std::env::var("GYROLAT_ISA").ok();
        let widest = *Isa::available().last().unwrap_or(&Isa::BASELINE);
        let measured = |isa: Isa| match isa.set {
            InstructionSet::Avx512 => Isa {
                lookup: faster(isa),
                ..isa
            },
            _ => isa,
        };
        match asked.as_deref() {
            Some("avx512") => Isa::available()
                .iter()
                .find(|i| i.set == InstructionSet::Avx512)
                .map(|&i| measured(i)),
            Some(name) => Isa::available().iter().find(|i| i.name() == name).copied(),
            None => None,
        }
        .unwrap_or_else(|| measured(widest))
    }
}

/// Whether this CPU runs `set`.
fn has(set: InstructionSet) -> bool {
    match set {
        InstructionSet::Baseline => true,
        #[cfg(target_arch = "x86_64")]
        InstructionSet::Avx2 => is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"),
        #[cfg(target_arch = "x86_64")]
        InstructionSet::Avx512 => {
            has(InstructionSet::Avx2)
                && is_x86_feature_detected!("avx512f")
                && is_x86_feature_detected!("avx512dq")
                && is_x86_feature_detected!("avx512vl")
        }
        #[cfg(not(target_arch = "x86_64"))]
        _ => false,
    }
}

/// The paths the bit-identity tests must find on this machine, so that a
/// test machine without one fails instead of silently testing less:
/// `GYROLAT_EXPECT_ISA` (names of [`Isa::name`], comma-separated), by
/// default every path the kernels have code for on this architecture (on
/// x86-64 the baseline, AVX2 and both AVX-512 lookups).
pub fn expected() -> Vec<String> {
    match std::env::var("GYROLAT_EXPECT_ISA") {
        Ok(v) => v
            .split(',')
            .map(|n| n.trim().to_string())
            .filter(|n| !n.is_empty())
            .collect(),
        Err(_) if cfg!(target_arch = "x86_64") => {
            ["baseline", "avx2", "avx512-gather", "avx512-loads"]
                .map(String::from)
                .to_vec()
        }
        Err(_) => vec!["baseline".to_string()],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every expected path is available here ([`expected`]): the tests
    /// that compare every available path with the baseline then cover it.
    /// On a machine without AVX-512, `GYROLAT_EXPECT_ISA=baseline,avx2`
    /// says so.
    #[test]
    fn every_expected_instruction_set_is_present() {
        let names: Vec<&str> = Isa::available().iter().map(|i| i.name()).collect();
        for want in expected() {
            assert!(
                names.contains(&want.as_str()),
                "{want} is expected (GYROLAT_EXPECT_ISA) but this CPU runs only {names:?}"
            );
        }
    }

    /// Tokens exist only for what the CPU runs, and every available path
    /// round-trips through its name.
    #[test]
    fn tokens_are_only_made_for_what_the_cpu_runs() {
        use InstructionSet::*;
        for set in [Baseline, Avx2, Avx512] {
            for lookup in [Lookup::Gather, Lookup::Loads] {
                let t = Isa::new(set, lookup);
                assert_eq!(t.is_some(), has(set), "{set:?}");
                assert_eq!(t.is_some(), Isa::available().iter().any(|i| i.set == set));
            }
        }
        assert_eq!(Isa::available()[0], Isa::BASELINE);
        assert!(Isa::available().contains(&Isa::choose(|i| i.lookup())));
        let names: Vec<&str> = Isa::available().iter().map(|i| i.name()).collect();
        let mut distinct = names.clone();
        distinct.dedup();
        assert_eq!(names, distinct);
    }
}
