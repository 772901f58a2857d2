//! Which SIMD instruction sets this processor has, detected once at run time.
//!
//! The build is portable x86-64 (SSE2). The hot kernels (the batch evaluator, the frequency
//! response) are plain Rust over fixed-size lane arrays, compiled a second and third time with
//! `#[target_feature]` for AVX2 and AVX-512F, and call the copy for the widest set found here.
//! Every copy performs the same IEEE operations lane by lane (no fused multiply-add), so they
//! give identical numbers; wider vectors only do more lanes per instruction.

use serde::Serialize;

use crate::error::{Error, Result};

/// The instruction sets the SIMD kernels can be run with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum InstructionSet {
    /// 512-bit vectors (AVX-512F).
    Avx512,
    /// 256-bit vectors (AVX2).
    Avx2,
    /// The portable build's own instructions (SSE2 on x86-64).
    Portable,
}

/// The instruction sets this processor can run the SIMD kernels with, widest first (detected
/// once).
pub fn available_instruction_sets() -> &'static [InstructionSet] {
    static DETECTED: std::sync::OnceLock<Vec<InstructionSet>> = std::sync::OnceLock::new();
    DETECTED.get_or_init(|| {
        let mut sets = Vec::new();
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                sets.push(InstructionSet::Avx512);
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                sets.push(InstructionSet::Avx2);
            }
        }
        sets.push(InstructionSet::Portable);
        sets
    })
}

/// The instruction set the SIMD kernels use on this processor: the widest available.
pub fn instruction_set() -> InstructionSet {
    available_instruction_sets()[0]
}

/// Checks that the processor has `set`.
///
/// # Errors
/// [`Error::InstructionSetUnavailable`] naming the sets it has.
pub(crate) fn require(set: InstructionSet) -> Result<()> {
    if available_instruction_sets().contains(&set) {
        Ok(())
    } else {
        Err(Error::InstructionSetUnavailable {
            requested: format!("{set:?}"),
            available: format!("{:?}", available_instruction_sets()),
        })
    }
}
