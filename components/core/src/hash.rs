//! FNV-1a, the one non-cryptographic hash of torsion (Fowler–Noll–Vo, variant 1a): study
//! fingerprints, the deterministic FMU GUID, FMU state checksums, the import cache's keys and
//! the FMU binary's source hash. For every byte `b`: `h = (h XOR b) · prime` (wrapping), from
//! the offset basis (64 bit: basis `0xcbf29ce484222325`, prime `0x100000001b3`; 128 bit:
//! basis `0x6c62272e07bb014262b821756295c58d`, prime `2^88 + 0x13b`).

/// 64-bit offset basis.
pub const FNV64_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
/// 64-bit prime.
pub const FNV64_PRIME: u64 = 0x0000_0100_0000_01b3;
/// 128-bit offset basis.
pub const FNV128_OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
/// 128-bit prime.
pub const FNV128_PRIME: u128 = 0x0000000001000000000000000000013B;

/// 64-bit FNV-1a of `data`.
pub fn fnv1a64(data: &[u8]) -> u64 {
    Fnv1a64::new().update(data).finish()
}

/// 128-bit FNV-1a of `data`.
pub fn fnv1a128(data: &[u8]) -> u128 {
    data.iter().fold(FNV128_OFFSET, |h, &b| (h ^ u128::from(b)).wrapping_mul(FNV128_PRIME))
}

/// A 64-bit FNV-1a over data given in pieces (`update` in order = one [`fnv1a64`] of the
/// concatenation).
#[derive(Debug, Clone, Copy)]
pub struct Fnv1a64(u64);

impl Default for Fnv1a64 {
    fn default() -> Self {
        Fnv1a64(FNV64_OFFSET)
    }
}

impl Fnv1a64 {
    /// The offset basis.
    pub fn new() -> Self {
        Self::default()
    }
    /// Hash in `data`.
    pub fn update(mut self, data: &[u8]) -> Self {
        self.0 = data.iter().fold(self.0, |h, &b| (h ^ u64::from(b)).wrapping_mul(FNV64_PRIME));
        self
    }
    /// The hash so far.
    pub fn finish(self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference values of the FNV specification (draft-eastlake-fnv, test vectors).
    #[test]
    fn published_test_vectors() {
        assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x85944171f73967e8);
        assert_eq!(fnv1a128(b""), FNV128_OFFSET);
        assert_eq!(fnv1a128(b"a"), 0xd228cb696f1a8caf78912b704e4a8964);
        assert_eq!(Fnv1a64::new().update(b"foo").update(b"bar").finish(), fnv1a64(b"foobar"));
    }
}
