//! A row of standard normal draws from a noise stream: the very values
//! `rand_distr::StandardNormal` draws one by one from the same
//! [`ChaCha8Rng`], in bulk and faster.
//!
//! The image noise ([`crate::imaging`]) and the stereo pair's intensity
//! noise draw one normal per value of every row of every frame — tens of
//! millions per trial — each through the generator's block buffer and the
//! distribution's ziggurat (Doornik's ZIGNOR, as `rand_distr` implements
//! it). [`fill_standard_normal`] reads the stream's 32-bit words a block
//! at a time and settles most draws itself, by the library's own
//! arithmetic on the library's own layers: a draw whose 64 bits fall in
//! layer `i` with `|u·x_i| < x_{i+1}` is `u·x_i`, the same operations in
//! the same order as the library's first test; every other draw (about 1 %:
//! the wedges, the tail and the top two layers) is handed to
//! `StandardNormal` itself, positioned at the same word, so it redraws the
//! same bits and goes on from there.
//!
//! The layers `x_i` are not copied from the library: they are read off the
//! distribution at first use, by sampling it from a scripted stream whose
//! first draw lands in layer `i` with `u = 2⁻¹⁰` (exact, so the sample is
//! `x_i·2⁻¹⁰` exactly). A self-check against the library on a fixed stream
//! decides whether the fast path is used at all; if a later `rand_distr`
//! drew its normals differently, every draw would go to the library.

use std::sync::OnceLock;

use rand::RngCore;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Words of one ChaCha block buffer (four 64-byte blocks), as
/// `rand_core::block::BlockRng` holds them.
const WORDS: usize = 64;

/// Fills `out` with successive `StandardNormal` samples (as `f32`) drawn
/// from `rng`: bit for bit the values of
/// `out.iter_mut().for_each(|o| *o = StandardNormal.sample(&mut rng))`.
///
/// `rng` is taken by value: the stream is read ahead a block at a time,
/// so its state after the call is not that of the one-by-one draws.
pub(crate) fn fill_standard_normal(rng: ChaCha8Rng, out: &mut [f32]) {
    let mut s = WordStream::new(rng);
    let Some(layers) = layers() else {
        for o in out.iter_mut() {
            *o = StandardNormal.sample(&mut s);
        }
        return;
    };
    let mut k = 0;
    while k < out.len() {
        if s.at >= WORDS {
            s.refill();
        }
        // The rest of the buffer's draws at once, when they start on a
        // draw's boundary; then the draw the block stopped at, by the
        // library from its own word.
        let n = ((WORDS - s.at) / 2).min(out.len() - k);
        if s.at % 2 == 0 && n > 1 {
            let settled = layers.block(&s.words[s.at..s.at + 2 * n], &mut out[k..k + n]);
            s.at += 2 * settled;
            k += settled;
            if settled == n {
                continue;
            }
        }
        out[k] = layers.draw(&mut s);
        k += 1;
    }
}

/// A [`ChaCha8Rng`]'s output word by word, with the semantics of the
/// block buffer it keeps itself (`BlockRng`): a `u64` is two consecutive
/// words, low first, and one that straddles a refill takes the last word
/// of the old block and the first of the new.
struct WordStream {
    rng: ChaCha8Rng,
    words: [u32; WORDS],
    /// The next unread word; `WORDS` when the buffer is spent.
    at: usize,
}

impl WordStream {
    fn new(rng: ChaCha8Rng) -> Self {
        WordStream {
            rng,
            words: [0; WORDS],
            at: WORDS,
        }
    }

    /// The next block of words. `fill_bytes` on the generator copies its
    /// words in order as little-endian bytes, a whole buffer from a fresh
    /// or spent one.
    fn refill(&mut self) {
        let mut bytes = [0u8; 4 * WORDS];
        self.rng.fill_bytes(&mut bytes);
        for (w, b) in self.words.iter_mut().zip(bytes.chunks_exact(4)) {
            *w = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        }
        self.at = 0;
    }
}

impl RngCore for WordStream {
    fn next_u32(&mut self) -> u32 {
        if self.at >= WORDS {
            self.refill();
        }
        let w = self.words[self.at];
        self.at += 1;
        w
    }

    fn next_u64(&mut self) -> u64 {
        if self.at + 1 < WORDS {
            let v = u64::from(self.words[self.at]) | (u64::from(self.words[self.at + 1]) << 32);
            self.at += 2;
            v
        } else if self.at >= WORDS {
            self.refill();
            self.at = 2;
            u64::from(self.words[0]) | (u64::from(self.words[1]) << 32)
        } else {
            let lo = u64::from(self.words[WORDS - 1]);
            self.refill();
            self.at = 1;
            lo | (u64::from(self.words[0]) << 32)
        }
    }

    fn fill_bytes(&mut self, dest: &mut [u8]) {
        // Whole words, as the block buffer gives them (a partial last word
        // is used up).
        for chunk in dest.chunks_mut(4) {
            let w = self.next_u32().to_le_bytes();
            chunk.copy_from_slice(&w[..chunk.len()]);
        }
    }
}

/// The ziggurat's layers as `StandardNormal` samples them.
struct Layers {
    /// `x_i`, the layer's half-width.
    x: [f64; 256],
    /// `x_{i+1}`, below which a draw of layer `i` is inside its box;
    /// `-∞` for a layer whose draws all go to the library.
    inner: [f64; 256],
}

impl Layers {
    /// One sample: the library's first test settled here when it passes,
    /// the library from the same word when not.
    #[inline(always)]
    fn draw(&self, s: &mut WordStream) -> f32 {
        if s.at >= WORDS {
            s.refill();
        }
        if let (Some(&lo), Some(&hi)) = (s.words.get(s.at), s.words.get(s.at + 1)) {
            let bits = u64::from(lo) | (u64::from(hi) << 32);
            let i = bits as u8;
            // The 52 high bits as a float in [2, 4), less 3: u in [-1, 1).
            let u = f64::from_bits((bits >> 12) | (1024 << 52)) - 3.0;
            let x = u * self.x[usize::from(i)];
            if x.abs() < self.inner[usize::from(i)] {
                s.at += 2;
                return x as f32;
            }
        }
        library_draw(s)
    }

    /// The candidate draws of `words` (two a draw) into `out`, and how
    /// many of them, from the first, the fast path settles: those values of
    /// `out` are the draws, the rest are to be drawn again.
    fn block(&self, words: &[u32], out: &mut [f32]) -> usize {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2.
            return unsafe { self.block_avx2(words, out) };
        }
        self.block_plain(words, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn block_avx2(&self, words: &[u32], out: &mut [f32]) -> usize {
        self.block_plain(words, out)
    }

    /// [`Self::block`] in plain Rust: one loop without branches the
    /// compiler vectorises (the table lookups stay scalar: explicit AVX2
    /// gathers measured no faster), then the first draw it did not settle.
    #[inline(always)]
    fn block_plain(&self, words: &[u32], out: &mut [f32]) -> usize {
        let mut inside = [false; WORDS / 2];
        for ((o, w), inside) in out.iter_mut().zip(words.chunks_exact(2)).zip(inside.iter_mut()) {
            let bits = u64::from(w[0]) | (u64::from(w[1]) << 32);
            let i = usize::from(bits as u8);
            let u = f64::from_bits((bits >> 12) | (1024 << 52)) - 3.0;
            let x = u * self.x[i];
            *inside = x.abs() < self.inner[i];
            *o = x as f32;
        }
        inside[..out.len()].iter().position(|&b| !b).unwrap_or(out.len())
    }

    /// The layers read off `StandardNormal` (see the module's docs), if
    /// enough of them are found and the fast path then draws what the
    /// library draws on a fixed stream.
    fn read() -> Option<Layers> {
        // u = 2⁻¹⁰: the 52 bits of 3 + 2⁻¹⁰ in [2, 4).
        const U_BITS: u64 = (1 << 51) | (1 << 41);
        let mut x = [f64::NAN; 256];
        for (i, xi) in x.iter_mut().enumerate() {
            let mut script = Script::new((U_BITS << 12) | i as u64);
            let v: f64 = StandardNormal.sample(&mut script);
            if script.drawn == 1 && v.is_finite() && v > 0.0 {
                *xi = v * 1024.0;
            }
        }
        let mut inner = [f64::NEG_INFINITY; 256];
        for i in 0..255 {
            if x[i].is_finite() && x[i + 1].is_finite() {
                inner[i] = x[i + 1];
            }
        }
        if inner.iter().filter(|v| v.is_finite()).count() < 200 {
            return None;
        }
        let layers = Layers { x, inner };
        layers.agrees_with_the_library().then_some(layers)
    }

    /// Whether 4096 draws of the fast path from a fixed stream are the
    /// library's.
    fn agrees_with_the_library(&self) -> bool {
        use rand::SeedableRng;
        let mut fast = WordStream::new(ChaCha8Rng::seed_from_u64(0x5EED_2026));
        let mut slow = ChaCha8Rng::seed_from_u64(0x5EED_2026);
        (0..4096).all(|_| {
            let a = self.draw(&mut fast);
            let b: f32 = StandardNormal.sample(&mut slow);
            a.to_bits() == b.to_bits()
        })
    }
}

/// A draw the fast path leaves to the library (about one in a hundred),
/// out of line so that the fast path keeps its registers.
#[cold]
#[inline(never)]
fn library_draw(s: &mut WordStream) -> f32 {
    StandardNormal.sample(s)
}

/// The layers, read once per process; `None` if the library's draws could
/// not be followed (every draw then goes to the library).
fn layers() -> Option<&'static Layers> {
    static LAYERS: OnceLock<Option<Layers>> = OnceLock::new();
    LAYERS.get_or_init(Layers::read).as_ref()
}

/// A stream that gives `first`, then zeros once, then a draw inside layer
/// 128's box for ever: a sample that does not stop at `first` ends on the
/// third draw or soon after, and says so by the count of its draws.
struct Script {
    first: u64,
    drawn: usize,
}

impl Script {
    fn new(first: u64) -> Self {
        Script { first, drawn: 0 }
    }
}

impl RngCore for Script {
    fn next_u32(&mut self) -> u32 {
        self.next_u64() as u32
    }

    fn next_u64(&mut self) -> u64 {
        const SETTLED: u64 = (((1 << 51) | (1 << 41)) << 12) | 128;
        self.drawn += 1;
        match self.drawn {
            1 => self.first,
            2 => 0,
            _ => SETTLED,
        }
    }

    fn fill_bytes(&mut self, dest: &mut [u8]) {
        for chunk in dest.chunks_mut(8) {
            let w = self.next_u64().to_le_bytes();
            chunk.copy_from_slice(&w[..chunk.len()]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_layers_are_read_and_narrow_upwards() {
        let l = layers().expect("the fast path agrees with rand_distr");
        // Every layer but the top two settles draws: the top one's box is
        // empty (x_256 = 0), so no one-draw sample reads its x_255, the
        // bound of the layer below.
        assert_eq!(l.inner.iter().filter(|v| v.is_finite()).count(), 254);
        assert!(l.inner[254] == f64::NEG_INFINITY && l.inner[255] == f64::NEG_INFINITY);
        assert!(l.x[255].is_nan());
        // The base strip is wider than the first box (it holds the tail);
        // the boxes narrow from there to the top.
        assert!(l.x[0] > l.x[1]);
        assert!(l.x[1..255].windows(2).all(|w| w[0] > w[1] && w[1] > 0.0));
        assert!((3.0..4.0).contains(&l.x[1]), "R = {}", l.x[1]);
    }

    #[test]
    fn a_row_is_what_the_library_draws_one_by_one() {
        // Rows of several lengths (a block boundary falls inside most
        // draws' words at some row), enough of them for thousands of
        // draws outside the boxes and a few in the tail.
        let mut beyond_3_sigma = 0usize;
        for seed in 0..600u64 {
            let n = [1, 31, 32, 33, 640, 1920, 7][seed as usize % 7];
            let mut fast = vec![0.0f32; n];
            fill_standard_normal(ChaCha8Rng::seed_from_u64(seed), &mut fast);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            for (k, &a) in fast.iter().enumerate() {
                let b: f32 = StandardNormal.sample(&mut rng);
                assert_eq!(a.to_bits(), b.to_bits(), "seed {seed}, draw {k}: {a} vs {b}");
                if b.abs() as f64 > 3.0 {
                    beyond_3_sigma += 1;
                }
            }
        }
        assert!(beyond_3_sigma > 100, "{beyond_3_sigma} draws beyond 3σ");
    }

    #[test]
    fn the_plain_block_settles_what_the_dispatched_one_does() {
        let l = layers().unwrap();
        let mut s = WordStream::new(ChaCha8Rng::seed_from_u64(9));
        for _ in 0..200 {
            s.refill();
            let (mut a, mut b) = ([0.0f32; WORDS / 2], [0.0f32; WORDS / 2]);
            let n = l.block(&s.words, &mut a);
            assert_eq!(l.block_plain(&s.words, &mut b), n);
            assert_eq!(
                a[..n].iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                b[..n].iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );
        }
    }

    #[test]
    fn the_word_stream_is_the_generators_stream() {
        let mut a = WordStream::new(ChaCha8Rng::seed_from_u64(3));
        let mut b = ChaCha8Rng::seed_from_u64(3);
        // Odd word counts put u64 draws across block boundaries.
        for k in 0..500 {
            if k % 7 == 3 {
                assert_eq!(a.next_u32(), b.next_u32());
            } else {
                assert_eq!(a.next_u64(), b.next_u64());
            }
        }
        let (mut x, mut y) = ([0u8; 37], [0u8; 37]);
        a.fill_bytes(&mut x);
        b.fill_bytes(&mut y);
        assert_eq!(x, y);
        assert_eq!(a.next_u64(), b.next_u64());
    }
}
