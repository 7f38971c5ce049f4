//! Large host arrays allocated fallibly: an image that does not fit in
//! memory is an error naming what it needed, not an abort.

use anyhow::{anyhow, Result};

/// `n` copies of `v`, or an error naming `what` and the bytes it needs.
pub fn try_filled<T: Clone>(n: usize, v: T, what: &str) -> Result<Vec<T>> {
    let mut out = Vec::new();
    let bytes = (n as f64) * std::mem::size_of::<T>() as f64;
    out.try_reserve_exact(n).map_err(|_| anyhow!("{what} needs {:.1} GiB of memory, more than can be allocated", bytes / (1u64 << 30) as f64))?;
    out.resize(n, v);
    Ok(out)
}

#[cfg(test)]
mod tests {
    #[test]
    fn too_much_is_an_error() {
        let e = super::try_filled(usize::MAX / 16, 0u64, "a test array").unwrap_err().to_string();
        assert!(e.starts_with("a test array needs") && e.contains("GiB"), "{e}");
        assert_eq!(super::try_filled(3, 7u8, "x").unwrap(), [7, 7, 7]);
    }
}
