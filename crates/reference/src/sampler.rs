//! Where a path's random numbers come from: stratified per pixel, as Mitsuba's `stratified`
//! sampler and pbrt's `StratifiedSampler` do.
//!
//! Every 2D decision of a path (the pixel position, each light sample, each BSDF sample) is
//! one *dimension*. Within a pixel, the `spp` samples of a dimension fall one per cell of an
//! `m × n` grid over `[0, 1)²` (`m = ⌈√spp⌉`, `n = ⌈spp / m⌉`), at a uniform random point of
//! the cell: a jittered grid. Each dimension assigns samples to cells by its own permutation,
//! so dimensions are not correlated with each other ("padding", pbrt §8.5). The permutation
//! is a keyed bijection of the cells shifted by a uniform random offset, so for any one sample
//! the cell is exactly uniform and the estimate is unbiased; the keys, offsets and jitters come
//! from the pixel's random stream, which depends on the seed: two seeds give independent
//! estimates.

use crate::rng::{mix64, Pcg32};

/// A source of 2D sample points in `[0, 1)²`, one per call, for the decisions of one path.
pub trait Sampler {
    /// The next 2D point.
    fn next_2d(&mut self) -> (f64, f64);
}

/// Independent uniform points (no stratification).
impl Sampler for Pcg32 {
    fn next_2d(&mut self) -> (f64, f64) {
        (self.next_f64(), self.next_f64())
    }
}

/// The strata of one pixel: the grid and the key of its permutations.
#[derive(Clone, Debug)]
pub struct PixelStrata {
    m: u32,
    n: u32,
    key: u64,
}

impl PixelStrata {
    /// The strata for `spp` samples (at least 1), keyed from `rng` (the pixel's stream).
    pub fn new(spp: u32, rng: &mut Pcg32) -> Self {
        let spp = spp.max(1);
        let m = f64::from(spp).sqrt().ceil() as u32;
        let n = spp.div_ceil(m);
        let key = (u64::from(rng.next_u32()) << 32) | u64::from(rng.next_u32());
        Self { m, n, key }
    }

    /// Sample `k`'s sampler, drawing its jitters from `rng`.
    pub fn sample<'a>(&'a self, k: u32, rng: &'a mut Pcg32) -> Stratified<'a> {
        Stratified {
            strata: self,
            k,
            dim: 0,
            rng,
        }
    }

    /// The cell of sample `k` in dimension `dim`.
    fn cell(&self, k: u32, dim: u32) -> u32 {
        let total = self.m * self.n;
        let key = mix64(self.key ^ mix64(u64::from(dim) + 1));
        let shift = (mix64(key ^ 0x5851_F42D_4C95_7F2D) % u64::from(total)) as u32;
        (permute(k, total, key) + shift) % total
    }
}

/// One sample's stratified points: dimension after dimension.
pub struct Stratified<'a> {
    strata: &'a PixelStrata,
    k: u32,
    dim: u32,
    rng: &'a mut Pcg32,
}

impl Sampler for Stratified<'_> {
    fn next_2d(&mut self) -> (f64, f64) {
        let s = self.strata;
        let c = s.cell(self.k, self.dim);
        self.dim += 1;
        let (cx, cy) = (c % s.m, c / s.m);
        (
            (f64::from(cx) + self.rng.next_f64()) / f64::from(s.m),
            (f64::from(cy) + self.rng.next_f64()) / f64::from(s.n),
        )
    }
}

/// A bijection of `0..len` chosen by `key`: rounds of bijections of the `b`-bit integers
/// (`2^b ≥ len`: xor, multiplication by an odd number, xorshift, addition, all modulo `2^b`),
/// walked until the value falls below `len`.
fn permute(i: u32, len: u32, key: u64) -> u32 {
    if len <= 1 {
        return 0;
    }
    let bits = 32 - (len - 1).leading_zeros();
    let mask = if bits == 32 {
        u32::MAX
    } else {
        (1 << bits) - 1
    };
    let half = bits.div_ceil(2);
    let (k0, k1) = (key as u32, (key >> 32) as u32);
    let mut x = i;
    loop {
        x = (x ^ k0) & mask;
        x = x.wrapping_mul(0x9E37_79B1) & mask;
        x ^= x >> half;
        x = x.wrapping_add(k1) & mask;
        x = x.wrapping_mul(0x85EB_CA77 | 1) & mask;
        x ^= x >> half.max(1);
        x = (x ^ k1.rotate_left(13)) & mask;
        x = x.wrapping_mul(0xC2B2_AE3D) & mask;
        x ^= x >> 1;
        if x < len {
            return x;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_is_a_bijection() {
        for len in [1, 2, 3, 7, 8, 9, 64, 100, 1000, 4096] {
            for key in [0, 1, 0xDEAD_BEEF_1234_5678, u64::MAX] {
                let mut seen = vec![false; len as usize];
                for i in 0..len {
                    let p = permute(i, len, key);
                    assert!(p < len && !seen[p as usize], "len {len} key {key}");
                    seen[p as usize] = true;
                }
            }
        }
    }

    #[test]
    fn every_dimension_puts_one_sample_per_cell() {
        let mut rng = Pcg32::new(3, 4);
        let strata = PixelStrata::new(64, &mut rng);
        for dim in 0..6 {
            let mut cells: Vec<u32> = (0..64).map(|k| strata.cell(k, dim)).collect();
            cells.sort_unstable();
            assert_eq!(cells, (0..64).collect::<Vec<_>>());
        }
        // Dimensions are permuted differently.
        assert!((0..64).any(|k| strata.cell(k, 0) != strata.cell(k, 1)));
    }
}
