//! Which of tract's kernels the networks run on. tract picks its matrix
//! kernels by the CPU's instruction set (AVX-512, AVX2 and FMA, NEON, ...),
//! so the networks' outputs differ in their last bits between CPUs and,
//! rarely, an nn plan with them (README, "Determinism"). Its generic
//! kernels use no CPU-specific instruction: [`use_portable`] asks for them
//! on x86-64, where every machine then computes the same outputs, at about
//! 1.5x the networks' time.

use tract_onnx::tract_core::tract_linalg::{isa, knobs};

/// The x86-64 instruction-set features tract's kernels may use, all taken
/// out by [`use_portable`] (tract's own names, `TRACT_CPU_ISA`'s syntax).
const X86_FEATURES: &[&str] = &[
    "avx",
    "avx2",
    "fma",
    "f16c",
    "avx512f",
    "avx512vnni",
    "avx512fp16",
    "avxvnni",
    "amx-int8",
    "amx-bf16",
];

/// Why the portable kernels cannot be had.
#[derive(Debug, thiserror::Error)]
pub enum KernelError {
    /// Not on x86-64: tract's kernels elsewhere (ARM's NEON ones) are the
    /// architecture's baseline and cannot be taken out.
    #[error(
        "--portable-kernels is for x86-64 only: on {0} tract's baseline kernels are the architecture's own, so outputs may still differ from an x86-64 machine's"
    )]
    Unsupported(&'static str),
    /// The kernels were chosen before the request (tract chooses once per
    /// process, at the first network it prepares).
    #[error(
        "--portable-kernels came too late: this process already chose tract's kernels ({0}); ask for them before any network is loaded"
    )]
    AlreadyChosen(String),
    /// `TRACT_CPU_ISA` names another architecture's feature, which tract
    /// would stop at.
    #[error(
        "TRACT_CPU_ISA: {token:?} is a feature of {arch}, and this machine is {here}; name only {here}'s features (tract's names, e.g. -avx512f,-fma)"
    )]
    ForeignFeature {
        /// The token as written.
        token: String,
        /// The architecture whose feature it names.
        arch: String,
        /// This machine's architecture.
        here: String,
    },
}

/// Checks `TRACT_CPU_ISA` (tract's edit of the features it detects, e.g.
/// `-avx512f,-fma`), where set, before tract reads it: a feature of another
/// architecture is refused by name here (tract would stop at it).
/// Names tract does not know it ignores, and so does this.
pub fn check_env() -> Result<(), KernelError> {
    let Ok(spec) = std::env::var(knobs::TRACT_CPU_ISA.name) else {
        return Ok(());
    };
    let Some(here) = isa::Arch::ALL.into_iter().find(|a| a.is_native()) else {
        return Ok(()); // no kernels of tract's own here: it edits nothing
    };
    for token in spec.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        let name = token.strip_prefix(['+', '-']).unwrap_or(token);
        if let Some(feature) = isa::Isa::ALL.into_iter().find(|i| i.name() == name)
            && feature.arch() != here
        {
            return Err(KernelError::ForeignFeature {
                token: token.to_string(),
                arch: feature.arch().to_string(),
                here: here.to_string(),
            });
        }
    }
    Ok(())
}

/// The instruction-set features tract's kernels use in this process
/// (`x86_64` alone for the generic kernels), in tract's names: what a bug
/// report should quote beside an nn plan.
pub fn kernels() -> String {
    format!("{:?}", isa::native())
}

/// Asks tract for its generic kernels for every network this process
/// runs. What `TRACT_CPU_ISA` already says stays, with every x86-64 feature
/// taken out after it. Must come before the first network is loaded.
pub fn use_portable() -> Result<(), KernelError> {
    if !cfg!(target_arch = "x86_64") {
        return Err(KernelError::Unsupported(std::env::consts::ARCH));
    }
    let mut spec = std::env::var(knobs::TRACT_CPU_ISA.name).unwrap_or_default();
    for f in X86_FEATURES {
        if !spec.is_empty() {
            spec.push(',');
        }
        spec.push('-');
        spec.push_str(f);
    }
    knobs::TRACT_CPU_ISA.set(Some(spec));
    let chosen = kernels();
    if chosen != "x86_64" {
        return Err(KernelError::AlreadyChosen(chosen));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Once this process's kernels are chosen with CPU features, asking for
    /// the portable ones is refused by name, not ignored.
    #[test]
    fn the_portable_kernels_asked_for_too_late_are_refused() {
        let chosen = kernels();
        match use_portable() {
            Ok(()) => assert_eq!(chosen, "x86_64", "accepted after {chosen}"),
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.contains("--portable-kernels")
                        && (msg.contains(&chosen) || msg.contains("x86-64 only")),
                    "{msg}"
                );
            }
        }
    }
}
