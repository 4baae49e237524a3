//! How much memory one input file may make Kiln allocate on the CPU, and how much GPU memory a
//! frame's targets may take.
//!
//! A loader estimates what a file will cost before it allocates: a glTF's accessors, a map's
//! decoded texels and mip chain. A file over the limit is refused with a message that names it,
//! the estimate and the limit, instead of the process being killed by the OS part way through.
//! The limit is per file, is 4 GiB unless set with `--memory-limit`, and the fuzz harness runs
//! with 1 GiB.

use std::sync::atomic::{AtomicU64, Ordering};

/// The limit when none is set: large enough for any texture a GPU can sample (16384² RGBA8
/// with its mips and float working copy) and glTF scenes of tens of millions of vertices.
pub const DEFAULT_MEMORY_LIMIT: u64 = 4 << 30;

static MEMORY_LIMIT: AtomicU64 = AtomicU64::new(DEFAULT_MEMORY_LIMIT);

/// The default budget of a frame's targets. Past it a software driver's allocation can be killed
/// by the OS before any error scope reports it, so Kiln refuses first.
pub const DEFAULT_GPU_BUDGET: u64 = 4 << 30;

static GPU_BUDGET: AtomicU64 = AtomicU64::new(DEFAULT_GPU_BUDGET);

/// What a frame's targets may take together on the GPU (`--gpu-budget`).
pub fn gpu_budget() -> u64 {
    GPU_BUDGET.load(Ordering::Relaxed)
}

pub fn set_gpu_budget(bytes: u64) {
    GPU_BUDGET.store(bytes, Ordering::Relaxed);
}

/// The limit in bytes that loaders hold one file to.
pub fn memory_limit() -> u64 {
    MEMORY_LIMIT.load(Ordering::Relaxed)
}

/// Sets the process-wide limit (from `--memory-limit`).
pub fn set_memory_limit(bytes: u64) {
    MEMORY_LIMIT.store(bytes, Ordering::Relaxed);
}

/// `4GiB`, `512 MiB`, `1.5GB` or a byte count, as `--memory-limit` takes it.
pub fn parse_size(text: &str) -> Result<u64, String> {
    let size: bytesize::ByteSize =
        text.trim().parse().map_err(|e| format!("`{text}` is not a size such as 4GiB or 512MiB: {e}"))?;
    if size.as_u64() == 0 {
        return Err(format!("`{text}`: the limit must be more than 0 bytes"));
    }
    Ok(size.as_u64())
}

/// `bytes` for messages, in binary units (`1.5 GiB`).
pub fn show(bytes: u64) -> String {
    bytesize::ByteSize::b(bytes).display().iec().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_in_binary_and_decimal_units() {
        assert_eq!(parse_size("4GiB"), Ok(4 << 30));
        assert_eq!(parse_size("512 MiB"), Ok(512 << 20));
        assert_eq!(parse_size("1GB"), Ok(1_000_000_000));
        assert_eq!(parse_size("1024"), Ok(1024));
        assert!(parse_size("lots").unwrap_err().contains("`lots`"));
        assert!(parse_size("0").is_err());
    }

    #[test]
    fn sizes_show_in_binary_units() {
        assert_eq!(show(4 << 30), "4.0 GiB");
    }
}
