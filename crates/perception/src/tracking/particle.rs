//! The colour-histogram particle filter of Sec. 6.2.2.1 (the tracker of the
//! thesis's ref. 93, in the manner of Pérez et al.'s colour-based probabilistic
//! tracking): an elliptical object region whose HSV histogram is compared
//! with the object model by the Bhattacharyya coefficient, background
//! subtraction against the pre-learned background image to reduce ambiguity
//! (pixels the background explains fall in a bin of their own, which the
//! model does not have), and a constant-velocity dynamic model.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::codes::FrameCodes;
use super::histogram::ColourHistogram;
use super::normal;
use crate::error::{PerceptionError, Result};

/// Particle-filter settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleParams {
    /// Number of particles.
    pub particles: usize,
    /// Standard deviation of the position noise per frame (pixels).
    pub sigma_position: f64,
    /// Standard deviation of the velocity noise per frame (pixels/frame).
    pub sigma_velocity: f64,
    /// Likelihood `exp(−λ·(1 − BC))`, BC the Bhattacharyya coefficient
    /// (`1 − BC` is the squared Bhattacharyya distance; Pérez et al. use λ = 20).
    pub lambda: f64,
    /// The object is lost in a frame where no particle's region reaches this
    /// Bhattacharyya coefficient with the model.
    pub min_bhattacharyya: f64,
    /// Pixels sampled (on a regular grid) per elliptical region, at most.
    pub max_samples: usize,
    /// Seed of the filter's generator (same seed, same trajectory).
    pub seed: u64,
}

impl Default for ParticleParams {
    fn default() -> Self {
        ParticleParams {
            particles: 100,
            sigma_position: 1.5,
            sigma_velocity: 0.5,
            lambda: 20.0,
            min_bhattacharyya: 0.3,
            max_samples: 160,
            seed: 0,
        }
    }
}

impl ParticleParams {
    /// Checks the settings; errors name the field.
    pub fn validate(&self) -> Result<()> {
        let bad = |f: &str, v: String| Err(PerceptionError::InvalidInput(format!("ParticleParams::{f} {v}")));
        if self.particles == 0 || self.particles > 1_000_000 {
            return bad("particles", format!("must be in 1..=1e6, got {}", self.particles));
        }
        for (f, v) in [
            ("sigma_position", self.sigma_position),
            ("sigma_velocity", self.sigma_velocity),
            ("lambda", self.lambda),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(f, format!("must be finite and ≥ 0, got {v}"));
            }
        }
        if !(0.0..=1.0).contains(&self.min_bhattacharyya) {
            return bad(
                "min_bhattacharyya",
                format!("must be in [0, 1], got {}", self.min_bhattacharyya),
            );
        }
        if self.max_samples == 0 {
            return bad("max_samples", "must be ≥ 1".into());
        }
        Ok(())
    }
}

/// Sample offsets of an axis-aligned elliptical region (pixels).
#[derive(Clone, Debug)]
pub(crate) struct Ellipse {
    pub(crate) offsets: Vec<(i32, i32)>,
}

impl Ellipse {
    /// Half-axes `half` (pixels), at most about `max_samples` offsets.
    pub(crate) fn new(half: [f64; 2], max_samples: usize) -> Ellipse {
        let (a, b) = (half[0].max(1.0), half[1].max(1.0));
        let area = std::f64::consts::PI * a * b;
        let stride = ((area / max_samples as f64).sqrt().ceil() as i32).max(1);
        let (ai, bi) = (a.ceil() as i32, b.ceil() as i32);
        let mut offsets = Vec::new();
        let mut dy = -(bi / stride) * stride;
        while dy <= bi {
            let mut dx = -(ai / stride) * stride;
            while dx <= ai {
                let (x, y) = (dx as f64 / a, dy as f64 / b);
                if x * x + y * y <= 1.0 {
                    offsets.push((dx, dy));
                }
                dx += stride;
            }
            dy += stride;
        }
        Ellipse { offsets }
    }
}

/// One frame's estimate of the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleEstimate {
    /// Weighted mean position `(u, v)` (pixels).
    pub position: [f64; 2],
    /// Weighted mean velocity (pixels/frame).
    pub velocity: [f64; 2],
    /// Best Bhattacharyya coefficient among the particles.
    pub best_bhattacharyya: f64,
}

/// The filter's state: particles `(u, v, u̇, v̇)` and their weights.
pub(crate) struct ParticleFilter {
    particles: Vec<[f64; 4]>,
    weights: Vec<f64>,
    scratch: Vec<[f64; 4]>,
    hist: Vec<f64>,
    rng: ChaCha8Rng,
    params: ParticleParams,
    ellipse: Ellipse,
    started: bool,
}

impl ParticleFilter {
    /// Particles at `start` (the object found in the first frame), at rest.
    pub(crate) fn new(start: [f64; 2], ellipse: Ellipse, n_bins: usize, params: ParticleParams) -> Self {
        let n = params.particles;
        ParticleFilter {
            particles: vec![[start[0], start[1], 0.0, 0.0]; n],
            weights: vec![1.0 / n as f64; n],
            scratch: Vec::with_capacity(n),
            hist: vec![0.0; n_bins],
            rng: ChaCha8Rng::seed_from_u64(params.seed),
            params,
            ellipse,
            started: false,
        }
    }

    /// Systematic resampling by the current weights.
    fn resample(&mut self) {
        let n = self.particles.len();
        let step = 1.0 / n as f64;
        let mut u = self.rng.random::<f64>() * step;
        let mut c = self.weights[0];
        let mut i = 0;
        self.scratch.clear();
        for _ in 0..n {
            while u > c && i + 1 < n {
                i += 1;
                c += self.weights[i];
            }
            self.scratch.push(self.particles[i]);
            u += step;
        }
        std::mem::swap(&mut self.particles, &mut self.scratch);
        self.weights.fill(step);
    }

    /// Constant-velocity prediction with Gaussian noise.
    fn predict(&mut self) {
        let (sp, sv) = (self.params.sigma_position, self.params.sigma_velocity);
        for p in &mut self.particles {
            p[0] += p[2] + sp * normal(&mut self.rng);
            p[1] += p[3] + sp * normal(&mut self.rng);
            p[2] += sv * normal(&mut self.rng);
            p[3] += sv * normal(&mut self.rng);
        }
    }

    /// Bhattacharyya coefficient of the region at `(u, v)` with `model`
    /// (normalised); pixels outside the image count as background.
    fn region_bc(&mut self, codes: &mut FrameCodes<'_>, u: f64, v: f64, model: &ColourHistogram) -> f64 {
        self.hist.fill(0.0);
        let (cu, cv) = (u.round() as i64, v.round() as i64);
        let bg = codes.background_bin() as usize;
        for &(dx, dy) in &self.ellipse.offsets {
            let c = codes.code_at(cu + dx as i64, cv + dy as i64).map_or(bg, |c| c as usize);
            self.hist[c] += 1.0;
        }
        let n = self.ellipse.offsets.len() as f64;
        self.hist.iter().zip(&model.bins).map(|(c, m)| (c / n * m).sqrt()).sum()
    }

    /// One frame: resample, predict (except on the first frame), weight by
    /// the colour likelihood. `frame` names the frame in a failure.
    pub(crate) fn step(
        &mut self,
        codes: &mut FrameCodes<'_>,
        model: &ColourHistogram,
        frame: usize,
    ) -> Result<ParticleEstimate> {
        if self.started {
            self.resample();
            self.predict();
        } else {
            // Spread the initial particles over the position uncertainty.
            let sp = self.params.sigma_position;
            for p in &mut self.particles {
                p[0] += sp * normal(&mut self.rng);
                p[1] += sp * normal(&mut self.rng);
            }
            self.started = true;
        }
        let mut best = 0.0f64;
        let mut logw = Vec::with_capacity(self.particles.len());
        for i in 0..self.particles.len() {
            let [u, v, ..] = self.particles[i];
            let bc = if u.is_finite() && v.is_finite() {
                self.region_bc(codes, u, v, model)
            } else {
                0.0
            };
            best = best.max(bc);
            logw.push(-self.params.lambda * (1.0 - bc));
        }
        if best < self.params.min_bhattacharyya {
            return Err(PerceptionError::NoObject {
                reason: format!(
                    "colour tracker lost the object at frame {frame}: best Bhattacharyya coefficient {best:.3} < min_bhattacharyya {}",
                    self.params.min_bhattacharyya
                ),
            });
        }
        let m = logw.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let mut sum = 0.0;
        for (w, l) in self.weights.iter_mut().zip(&logw) {
            *w = (l - m).exp();
            sum += *w;
        }
        let mut est = [0.0f64; 4];
        for (w, p) in self.weights.iter_mut().zip(&self.particles) {
            *w /= sum;
            for k in 0..4 {
                est[k] += *w * p[k];
            }
        }
        Ok(ParticleEstimate {
            position: [est[0], est[1]],
            velocity: [est[2], est[3]],
            best_bhattacharyya: best,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipse_samples_are_bounded() {
        let e = Ellipse::new([10.0, 20.0], 160);
        assert!(e.offsets.len() <= 220 && e.offsets.len() > 80, "{}", e.offsets.len());
        assert!(e
            .offsets
            .iter()
            .all(|&(x, y)| (x as f64 / 10.0).powi(2) + (y as f64 / 20.0).powi(2) <= 1.0));
        assert!(Ellipse::new([2.0, 2.0], 160).offsets.contains(&(0, 0)));
    }

    #[test]
    fn params_are_checked() {
        ParticleParams::default().validate().unwrap();
        let e = ParticleParams {
            particles: 0,
            ..Default::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("particles"), "{e}");
        let e = ParticleParams {
            lambda: f64::NAN,
            ..Default::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("lambda"), "{e}");
    }
}
