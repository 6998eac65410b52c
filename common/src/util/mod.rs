//! Small shared tools with no domain knowledge: the framing of binary files, atomic files,
//! JSON-lines logs that survive a crash, a stable hash, the reference tools' number lines, and
//! spreading work over the cores.

pub mod codec;
pub mod files;
pub mod hash;
pub mod jsonl;
pub mod numbers;
pub mod parallel;
