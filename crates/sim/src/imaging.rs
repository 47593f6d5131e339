//! Image noise of the colour and intensity cameras (realistic sensors).
//!
//! The EMVA 1288 linear camera model (EMVA Standard 1288, "Standard for
//! Characterization of Image Sensors and Cameras", release 3.1, 2016,
//! Sec. 2): a pixel collecting `μ_e` electrons reports `μ_y = K·μ_e` digital
//! numbers (DN), with photon shot noise (Poisson, variance `μ_e`) and a
//! signal-independent temporal dark ("read") noise σ_d, so
//!
//! `σ²_y = K²·σ²_d + K·μ_y`, i.e. `σ²_DN = μ_DN / G + σ²_read`
//!
//! with the system gain `G = 1/K` in e⁻/DN and `σ_read = K·σ_d` in DN.
//! The shot noise is drawn as a Gaussian of that variance (the Poisson
//! distribution's normal limit, accurate for the hundreds of electrons of a
//! lit 8-bit pixel). Each frame also has an exposure gain `1 + σ_e·ε` and,
//! for colour cameras, per-channel white-balance gains `1 + σ_wb·ε` (auto
//! exposure and auto white balance never settle exactly). The rendered 8-bit
//! values are taken as the noise-free signal μ_DN (linear in the light, as
//! the renderer's shading is); results are rounded and clipped to 0–255.
//!
//! Noise comes from a ChaCha8 stream per image row seeded by
//! `(seed, frame, row)` (salted apart from the depth noise's streams), the
//! frame's gains from one more stream of the frame: identical for any
//! thread count. A row's normals are drawn in bulk (the crate's `normals`: the
//! values `rand_distr::StandardNormal` draws one by one), then applied to
//! the row in one loop the compiler vectorises.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use crate::normals::fill_standard_normal;
use crate::scene::ImageNoise;
use crate::sensor::row_seed;

/// Salt separating the image-noise streams from the depth-noise streams.
const SALT: u64 = 0x5EED_1A6E_0000_0001;
/// The row index of the stream of a frame's gains.
const GAINS_ROW: u64 = u64::MAX;

/// A frame's exposure gain and per-channel white-balance gains.
pub fn frame_gains(noise: &ImageNoise, channels: usize, seed: u64, frame: u64) -> [f32; 3] {
    let mut rng = ChaCha8Rng::seed_from_u64(row_seed(seed ^ SALT, frame, GAINS_ROW));
    let e: f32 = StandardNormal.sample(&mut rng);
    let exposure = (1.0 + noise.exposure_jitter * e).max(0.0);
    let mut g = [exposure; 3];
    if channels == 3 {
        for c in g.iter_mut() {
            let w: f32 = StandardNormal.sample(&mut rng);
            *c *= (1.0 + noise.white_balance_jitter * w).max(0.0);
        }
    }
    g
}

/// Standard deviation (DN) of a pixel of mean `mu` DN: `√(μ/G + σ²_read)`.
pub fn noise_sigma(noise: &ImageNoise, mu: f32) -> f32 {
    (mu.max(0.0) / noise.gain_e_per_dn + noise.read_noise_dn * noise.read_noise_dn).sqrt()
}

/// Applies the frame's gains and the shot and read noise to an 8-bit image
/// of `channels` (1 or 3) interleaved channels, `width` pixels a row.
pub fn apply_noise(data: &mut [u8], width: usize, channels: usize, noise: &ImageNoise, seed: u64, frame: u64) {
    let gains = frame_gains(noise, channels, seed, frame);
    let row_len = width * channels;
    if row_len == 0 {
        return;
    }
    // μ and σ of every 8-bit value in every channel of this frame, by the
    // same arithmetic as per pixel: a table lookup instead of a division and
    // a square root per value.
    assert!(channels <= 3, "apply_noise: {channels} channels (1 to 3)");
    let mut table = NoiseTable {
        mu: [0.0; 1024],
        sigma: [0.0; 1024],
    };
    for (c, &g) in gains[..channels].iter().enumerate() {
        for x in 0..256 {
            let mu = x as f32 * g;
            table.mu[256 * c + x] = mu;
            table.sigma[256 * c + x] = noise_sigma(noise, mu);
        }
    }
    // Each value's table row: its channel's.
    let offsets: Vec<u16> = (0..row_len).map(|j| (256 * (j % channels)) as u16).collect();
    // The row's normals first, in stream order (`fill_standard_normal`:
    // the values `StandardNormal` draws one by one), then the values.
    data.par_chunks_mut(row_len)
        .enumerate()
        .for_each_init(Vec::new, |e, (v, row)| {
            e.resize(row.len(), 0.0);
            fill_standard_normal(ChaCha8Rng::seed_from_u64(row_seed(seed ^ SALT, frame, v as u64)), e);
            table.apply(row, e, &offsets);
        });
}

/// μ and σ of every 8-bit value of each channel (`256·channel + value`;
/// 1024 entries, so that any index masked to ten bits is in range).
struct NoiseTable {
    mu: [f32; 1024],
    sigma: [f32; 1024],
}

impl NoiseTable {
    /// `row[j] = round_to_u8(μ + σ·e[j])`, μ and σ of `row[j]` in the
    /// channel whose table starts at `offsets[j]`.
    fn apply(&self, row: &mut [u8], e: &[f32], offsets: &[u16]) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2.
            return unsafe { self.apply_avx2(row, e, offsets) };
        }
        self.apply_plain(row, e, offsets)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn apply_avx2(&self, row: &mut [u8], e: &[f32], offsets: &[u16]) {
        self.apply_plain(row, e, offsets)
    }

    /// One loop without branches, which the compiler vectorises (the
    /// table lookups stay scalar); the same operations per value either
    /// way.
    #[inline(always)]
    fn apply_plain(&self, row: &mut [u8], e: &[f32], offsets: &[u16]) {
        for ((px, &e), &off) in row.iter_mut().zip(e).zip(offsets) {
            let i = (usize::from(off) + usize::from(*px)) & 1023;
            *px = round_to_u8(self.mu[i] + self.sigma[i] * e);
        }
    }
}

/// `y.round().clamp(0.0, 255.0) as u8` for every `f32` (NaN to 0), without
/// the call to the C library's `roundf` that `f32::round` compiles to on a
/// baseline x86-64 target. Below 0.5 both give 0. From 0.5 up, `y + 0.5`
/// is exact or rounds to a value with the same integer part (`y` and
/// `y + 0.5` lie in one binade, or the sum is a multiple of `y`'s ulp below
/// the next integer), so its truncation is `y` rounded half away from
/// zero; `y` is limited to 256 first, where the sum is still exact, and the
/// clamp at 255 is taken on the integer. `y` is also raised to 0 first
/// (NaN too, by `max`), which changes nothing from 0.5 up and keeps the
/// truncated value in range for every `y`, so that a loop of these
/// vectorises (no per-lane conversion to `u8`).
#[inline]
// Not `clamp`: it keeps NaN, and the truncation below needs a number.
#[allow(clippy::manual_clamp)]
pub(crate) fn round_to_u8(y: f32) -> u8 {
    let z = y.max(0.0).min(256.0) + 0.5;
    // SAFETY: z lies in [0.5, 256.5] for every y (`max` takes 0 for NaN),
    // so its truncation is an i32.
    let r = unsafe { z.to_int_unchecked::<i32>() }.min(255) as u8;
    if y >= 0.5 {
        r
    } else {
        0
    }
}

/// `Some(x.round())` for `x ≥ 0.5`, `None` below 0.5 and for NaN, without
/// `roundf`: below 2²³ by truncating `x + 0.5` (exact there, as for
/// [`round_to_u8`]), above it `x` is an integer already. For the depth
/// models' positive quantities (disparity steps, millimetres), whose
/// values below 0.5 all mean "no measurement" or 0.
/// (The depth conversions now fold this test into their own branch-free
/// loops; it stays as their reference in the tests.)
#[cfg(test)]
#[inline]
pub(crate) fn round_from_half(x: f32) -> Option<f32> {
    (x >= 0.5).then(|| round_positive(x))
}

/// `round_from_half`'s value without its test: `x.round()` for every
/// `x ≥ 0.5`, an unspecified value below (no panic), and no branch, for
/// loops that decide with a select whether to keep it. Below 2²³, `x +
/// 0.5` fits an `i32`.
#[inline(always)]
pub(crate) fn round_positive(x: f32) -> f32 {
    if x < 8_388_608.0 {
        ((x + 0.5) as i32) as f32
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise(gain: f32, read: f32) -> ImageNoise {
        ImageNoise {
            gain_e_per_dn: gain,
            read_noise_dn: read,
            exposure_jitter: 0.0,
            white_balance_jitter: 0.0,
        }
    }

    fn stats(v: &[u8]) -> (f64, f64) {
        let n = v.len() as f64;
        let m = v.iter().map(|&x| x as f64).sum::<f64>() / n;
        let var = v.iter().map(|&x| (x as f64 - m).powi(2)).sum::<f64>() / (n - 1.0);
        (m, var)
    }

    /// The per-value arithmetic of [`apply_noise`], without its table.
    fn apply_noise_per_pixel(
        data: &mut [u8],
        width: usize,
        channels: usize,
        noise: &ImageNoise,
        seed: u64,
        frame: u64,
    ) {
        let gains = frame_gains(noise, channels, seed, frame);
        for (v, row) in data.chunks_mut(width * channels).enumerate() {
            let mut rng = ChaCha8Rng::seed_from_u64(row_seed(seed ^ SALT, frame, v as u64));
            for (i, px) in row.iter_mut().enumerate() {
                let mu = f32::from(*px) * gains[i % channels];
                let e: f32 = StandardNormal.sample(&mut rng);
                let y = mu + noise_sigma(noise, mu) * e;
                *px = y.round().clamp(0.0, 255.0) as u8;
            }
        }
    }

    /// Each half-integer k/2 of `ks` and its four neighbours either side,
    /// where rounding turns.
    fn near_halves(ks: std::ops::RangeInclusive<i32>) -> Vec<f32> {
        ks.flat_map(|k| {
            let mut y = k as f32 / 2.0;
            for _ in 0..4 {
                y = y.next_down();
            }
            (0..9).map(move |_| {
                let v = y;
                y = y.next_up();
                v
            })
        })
        .collect()
    }

    #[test]
    fn the_plain_noise_loop_is_the_dispatched_one() {
        let mut t = NoiseTable {
            mu: [0.0; 1024],
            sigma: [0.0; 1024],
        };
        for (k, (m, s)) in t.mu.iter_mut().zip(t.sigma.iter_mut()).enumerate() {
            *m = (k % 256) as f32 * (1.0 + (k / 256) as f32 * 0.01);
            *s = 0.5 + (k % 17) as f32;
        }
        let n = 3 * 641;
        let px: Vec<u8> = (0..n).map(|j| (j * 37 % 256) as u8).collect();
        let e: Vec<f32> = (0..n).map(|j| ((j * 7919) % 2001) as f32 / 250.0 - 4.0).collect();
        let off: Vec<u16> = (0..n).map(|j| (256 * (j % 3)) as u16).collect();
        let (mut a, mut b) = (px.clone(), px.clone());
        t.apply(&mut a, &e, &off);
        t.apply_plain(&mut b, &e, &off);
        assert_eq!(a, b);
        let want: Vec<u8> = (0..n)
            .map(|j| {
                let i = 256 * (j % 3) + usize::from(px[j]);
                (t.mu[i] + t.sigma[i] * e[j]).round().clamp(0.0, 255.0) as u8
            })
            .collect();
        assert_eq!(a, want);
    }

    #[test]
    fn rounding_to_u8_is_round_then_clamp() {
        use rand::Rng;
        let reference = |y: f32| y.round().clamp(0.0, 255.0) as u8;
        let check = |y: f32| assert_eq!(round_to_u8(y), reference(y), "{y:e} ({:#x})", y.to_bits());
        // Every 97th float from −300 to 300 (all 2·10⁹ would be too many
        // for a test), and each half-integer's neighbours.
        let (lo, hi) = (0.0f32.to_bits(), 300.0f32.to_bits());
        for b in (lo..=hi).step_by(97) {
            check(f32::from_bits(b));
            check(-f32::from_bits(b));
        }
        let one = near_halves(1..=1);
        assert!(one.len() == 9 && one.windows(2).all(|p| p[0] < p[1]) && one[4] == 0.5);
        for y in near_halves(-10..=600) {
            check(y);
        }
        for y in [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MAX,
            f32::MIN,
            1e9,
            -1e9,
            0.0,
            -0.0,
        ] {
            check(y);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..1_000_000 {
            check(f32::from_bits(rng.random()));
        }
    }

    #[test]
    fn rounding_from_a_half_is_round() {
        use rand::Rng;
        let check = |x: f32| {
            let want = (x >= 0.5).then(|| x.round());
            assert_eq!(round_from_half(x).map(f32::to_bits), want.map(f32::to_bits), "{x:e}");
        };
        for b in (0u32..=u32::MAX).step_by(4099) {
            check(f32::from_bits(b));
        }
        for y in near_halves(0..=2000) {
            check(y);
        }
        for x in [
            8_388_607.5f32,
            8_388_608.0,
            8_388_609.0,
            16_777_215.0,
            1e30,
            f32::INFINITY,
            f32::NAN,
            0.5,
            0.49999997,
        ] {
            check(x);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        for _ in 0..1_000_000 {
            check(rng.random_range(0.0f32..70_000.0));
        }
    }

    /// [`rounding_from_a_half_is_round`] on all 2³² bit patterns (`cargo
    /// test -p afford-sim --release --lib exhaustive -- --ignored` runs
    /// both exhaustive tests).
    #[test]
    #[ignore = "all 2^32 floats; run in release"]
    fn rounding_from_a_half_is_round_exhaustive() {
        let bad = (0..=u32::MAX)
            .into_par_iter()
            .map(f32::from_bits)
            .filter(|&x| round_from_half(x).map(f32::to_bits) != (x >= 0.5).then(|| x.round().to_bits()))
            .count();
        assert_eq!(bad, 0);
    }

    /// [`rounding_to_u8_is_round_then_clamp`] on all 2³² bit patterns
    /// (`cargo test -p afford-sim --release --lib exhaustive -- --ignored`,
    /// about 10 s once built).
    #[test]
    #[ignore = "all 2^32 floats; run in release"]
    fn rounding_to_u8_is_round_then_clamp_exhaustive() {
        let bad = (0..=u32::MAX)
            .into_par_iter()
            .map(f32::from_bits)
            .filter(|&y| round_to_u8(y) != y.round().clamp(0.0, 255.0) as u8)
            .count();
        assert_eq!(bad, 0);
    }

    #[test]
    fn the_table_gives_the_per_pixel_arithmetic_bit_for_bit() {
        use rand::Rng;
        let n = ImageNoise {
            exposure_jitter: 0.02,
            white_balance_jitter: 0.01,
            ..noise(15.0, 1.5)
        };
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for channels in [1, 3] {
            let img: Vec<u8> = (0..64 * 48 * channels).map(|_| rng.random()).collect();
            for frame in 0..4 {
                let (mut a, mut b) = (img.clone(), img.clone());
                apply_noise(&mut a, 64, channels, &n, 9, frame);
                apply_noise_per_pixel(&mut b, 64, channels, &n, 9, frame);
                assert_eq!(a, b, "{channels} channels, frame {frame}");
            }
        }
    }

    #[test]
    fn flat_patch_mean_and_variance_follow_the_emva_model() {
        // Flat patches at several levels: mean unchanged, variance μ/G + σ²_read
        // (+ 1/12 DN² of rounding), within 5 %.
        for (gain, read) in [(40.0f32, 0.8f32), (15.0, 1.5), (4.0, 2.0)] {
            let n = noise(gain, read);
            for level in [20u8, 80, 128, 200] {
                let mut img = vec![level; 200 * 200];
                apply_noise(&mut img, 200, 1, &n, 7, 3);
                let (m, var) = stats(&img);
                let want = level as f64 / gain as f64 + (read as f64).powi(2) + 1.0 / 12.0;
                assert!((m - level as f64).abs() < 0.05, "mean {m} for {level}");
                assert!(
                    (var / want - 1.0).abs() < 0.05,
                    "G {gain}, read {read}, level {level}: variance {var} vs model {want}"
                );
            }
        }
    }

    #[test]
    fn exposure_and_white_balance_gains_vary_per_frame() {
        let n = ImageNoise {
            exposure_jitter: 0.02,
            white_balance_jitter: 0.01,
            ..noise(40.0, 0.8)
        };
        let g: Vec<[f32; 3]> = (0..400).map(|f| frame_gains(&n, 3, 1, f)).collect();
        let ex: Vec<f64> = g
            .iter()
            .map(|g| g.iter().map(|&x| x as f64).sum::<f64>() / 3.0)
            .collect();
        let m = ex.iter().sum::<f64>() / ex.len() as f64;
        let sd = (ex.iter().map(|x| (x - m).powi(2)).sum::<f64>() / ex.len() as f64).sqrt();
        assert!((m - 1.0).abs() < 0.005, "mean gain {m}");
        // Exposure σ 0.02 plus a third of the channels' σ 0.01 each: √(0.02² + 0.01²/3).
        let want = (0.02f64.powi(2) + 0.01f64.powi(2) / 3.0).sqrt();
        assert!((sd / want - 1.0).abs() < 0.15, "gain sd {sd} vs {want}");
        // The channels differ within a frame (white balance).
        assert!(g.iter().filter(|g| g[0] != g[1]).count() > 390);
        // Greyscale frames get the exposure gain only.
        let grey = frame_gains(&n, 1, 1, 5);
        assert_eq!(grey[0], grey[1]);
    }

    #[test]
    fn noise_is_seeded_and_independent_of_thread_count() {
        let n = ImageNoise {
            exposure_jitter: 0.02,
            white_balance_jitter: 0.01,
            ..noise(15.0, 1.5)
        };
        let base: Vec<u8> = (0..120 * 90 * 3).map(|i| (i % 251) as u8).collect();
        let run = |seed: u64, frame: u64| {
            let mut v = base.clone();
            apply_noise(&mut v, 120, 3, &n, seed, frame);
            v
        };
        let a = run(3, 9);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let b = pool.install(|| run(3, 9));
        assert_eq!(a, b);
        assert_ne!(a, run(4, 9));
        assert_ne!(a, run(3, 10));
        assert_ne!(a, base);
    }
}
