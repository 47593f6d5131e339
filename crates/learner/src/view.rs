//! One data view (sensory modality): its scaling, its codebook and how the
//! codebook responds to a sample. The learner holds one `View` per
//! modality and a Hebbian map per connected pair, so further views (an
//! action view beside the object view, Sec. 8.3) are further values, not a
//! rewrite of the update.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::activation::Activation;
use crate::codebook::{check_sample, Codebook};
use crate::error::{LearnerError, Result};
use crate::lattice::{Lattice, LatticeShape};
use crate::neighbourhood::Neighbourhood;
use crate::scaling::{MinMaxScaler, OnlineScaler, Scaler};

/// How a view's raw features are scaled (see [`crate::scaling`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Scaling {
    /// Use features as given.
    Identity,
    /// Fitted min–max bounds (the thesis's normalisation).
    MinMax(MinMaxScaler),
    /// Running Gaussian estimates from the first sample on, mapping
    /// `μ ± width·σ` to `[0, 1]`.
    Online {
        /// Standard deviations either side of the mean mapped into the unit range.
        width: f64,
    },
}

impl Scaling {
    fn build(&self, dim: usize, field: &str) -> Result<Scaler> {
        Ok(match self {
            Scaling::Identity => Scaler::Identity { dim },
            Scaling::MinMax(s) => {
                if s.dim() != dim {
                    return Err(LearnerError::DimensionMismatch {
                        what: format!("{field} min-max bounds"),
                        expected: dim,
                        got: s.dim(),
                    });
                }
                Scaler::MinMax(s.clone())
            }
            Scaling::Online { width } => {
                Scaler::Online(OnlineScaler::new(dim, *width).map_err(|_| {
                    LearnerError::invalid(field, width, "an online scaling width > 0 standard deviations")
                })?)
            }
        })
    }
}

/// The configuration of one view's codebook.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewParams {
    /// Number of features `n`.
    pub dim: usize,
    /// Lattice rows (7 in the thesis).
    pub rows: usize,
    /// Lattice columns (7 in the thesis).
    pub cols: usize,
    /// Lattice arrangement (hexagonal in the thesis).
    pub shape: LatticeShape,
    /// Neighbourhood kernel of the SOM update and of Eq. 4.13.
    pub neighbourhood: Neighbourhood,
    /// Activation function (Eqs. 4.11–4.13).
    pub activation: Activation,
    /// Feature scaling.
    pub scaling: Scaling,
    /// Prototype components are initialised uniformly in `[init_low, init_high)`
    /// of the scaled space (Sec. 4.1.3.1); other initialisations replace
    /// the codebook after building ([`crate::learner::SelfSupervisedLearner::with_codebooks`]).
    pub init_low: f64,
    /// Upper bound of the uniform initialisation.
    pub init_high: f64,
    /// Feature names (e.g. CSV headers), empty when unnamed; kept with a
    /// saved model so that reports and later predictions can refer to them.
    #[serde(default)]
    pub names: Vec<String>,
}

impl ViewParams {
    /// The thesis's view: 7×7 hexagonal sheet, Gaussian neighbourhood,
    /// activations by Eq. 4.13, uniform initialisation in `[0, 1)`, features
    /// used as given.
    pub fn thesis(dim: usize) -> Self {
        ViewParams {
            dim,
            rows: 7,
            cols: 7,
            shape: LatticeShape::Hexagonal,
            neighbourhood: Neighbourhood::Gaussian,
            activation: Activation::Neighbourhood,
            scaling: Scaling::Identity,
            init_low: 0.0,
            init_high: 1.0,
            names: Vec::new(),
        }
    }

    pub(crate) fn check(&self, view: &str) -> Result<()> {
        if self.dim == 0 {
            return Err(LearnerError::invalid(
                field(view, "dim"),
                self.dim,
                "at least 1 feature",
            ));
        }
        Lattice::new(self.rows, self.cols, self.shape).map_err(|e| match e {
            LearnerError::InvalidParameter { name, value, allowed } => LearnerError::InvalidParameter {
                name: field(view, &name),
                value,
                allowed,
            },
            other => other,
        })?;
        if !(self.init_low.is_finite() && self.init_high.is_finite() && self.init_low < self.init_high) {
            return Err(LearnerError::invalid(
                field(view, "init_low"),
                format!("[{}, {})", self.init_low, self.init_high),
                "finite bounds with init_low < init_high",
            ));
        }
        self.scaling.build(self.dim, &field(view, "scaling"))?;
        if !self.names.is_empty() && self.names.len() != self.dim {
            return Err(LearnerError::invalid(
                field(view, "names"),
                format!("{} names", self.names.len()),
                format!("none, or one per feature ({})", self.dim),
            ));
        }
        Ok(())
    }
}

fn field(view: &str, name: &str) -> String {
    format!("{view}.{name}")
}

/// A view's response to one sample: the scaled sample, distances to every
/// prototype, the BMU and the activation distribution.
#[derive(Debug, Clone, Default)]
pub(crate) struct Response {
    pub scaled: Vec<f64>,
    pub distances: Vec<f64>,
    pub activations: Vec<f64>,
    /// The neighbourhood kernel around the BMU, `h^{w^c}(w^j)`.
    pub kernel: Vec<f64>,
    /// The kernel at each lattice level for `level_sigma` (a cache: the
    /// kernel depends on σ and the lattice distance only).
    level_kernel: Vec<f64>,
    level_sigma: Option<f64>,
    pub bmu: usize,
}

/// A data view: scaler, codebook and response functions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct View {
    scaler: Scaler,
    codebook: Codebook,
    neighbourhood: Neighbourhood,
    activation: Activation,
}

impl View {
    pub(crate) fn build<R: Rng + ?Sized>(p: &ViewParams, view: &str, rng: &mut R) -> Result<Self> {
        p.check(view)?;
        let lattice = Lattice::new(p.rows, p.cols, p.shape)?;
        let codebook = Codebook::random_uniform(lattice, p.dim, p.init_low, p.init_high, rng)?;
        Ok(View {
            scaler: p.scaling.build(p.dim, &field(view, "scaling"))?,
            codebook,
            neighbourhood: p.neighbourhood,
            activation: p.activation,
        })
    }

    /// The view's codebook.
    pub fn codebook(&self) -> &Codebook {
        &self.codebook
    }

    pub(crate) fn codebook_mut(&mut self) -> &mut Codebook {
        &mut self.codebook
    }

    pub(crate) fn replace_codebook(&mut self, cb: Codebook, what: &str) -> Result<()> {
        if cb.dim() != self.codebook.dim() || cb.len() != self.codebook.len() {
            return Err(LearnerError::DimensionMismatch {
                what: format!("{what} codebook (prototypes × features)"),
                expected: self.codebook.len() * self.codebook.dim(),
                got: cb.len() * cb.dim(),
            });
        }
        self.codebook = cb;
        Ok(())
    }

    /// The view's scaler.
    pub fn scaler(&self) -> &Scaler {
        &self.scaler
    }

    /// The neighbourhood kernel.
    pub fn neighbourhood(&self) -> Neighbourhood {
        self.neighbourhood
    }

    /// The activation function.
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// Number of features.
    pub fn dim(&self) -> usize {
        self.codebook.dim()
    }

    /// Validates a raw sample, lets an online scaler learn from it when
    /// `learn` is set, and computes the response into `r` with kernel
    /// width `sigma` for the activations.
    pub(crate) fn respond(&mut self, raw: &[f64], what: &str, learn: bool, sigma: f64, r: &mut Response) -> Result<()> {
        check_sample(raw, self.dim(), what)?;
        if learn {
            self.scaler.observe(raw);
        }
        self.respond_scaled(raw, sigma, r);
        Ok(())
    }

    fn respond_scaled(&self, raw: &[f64], sigma: f64, r: &mut Response) {
        let m = self.codebook.len();
        r.scaled.resize(raw.len(), 0.0);
        r.distances.resize(m, 0.0);
        r.activations.resize(m, 0.0);
        r.kernel.resize(m, 0.0);
        self.scaler.transform_into(raw, &mut r.scaled);
        self.codebook.distances_into(&r.scaled, &mut r.distances);
        let mut bmu = (0, f64::INFINITY);
        for (j, &d) in r.distances.iter().enumerate() {
            if d < bmu.1 {
                bmu = (j, d);
            }
        }
        r.bmu = bmu.0;
        let lattice = self.codebook.lattice();
        if r.level_sigma != Some(sigma) || r.level_kernel.len() != lattice.levels().len() {
            r.level_kernel.clear();
            r.level_kernel
                .extend(lattice.levels().iter().map(|&d| self.neighbourhood.strength(d, sigma)));
            r.level_sigma = Some(sigma);
        }
        for (h, &k) in r.kernel.iter_mut().zip(lattice.levels_from(r.bmu)) {
            *h = r.level_kernel[k as usize];
        }
        self.activation
            .distribution(&r.distances, &r.kernel, &mut r.activations);
    }

    /// Scales a raw sample after checking it (no scaler learning).
    pub fn scale(&self, raw: &[f64], what: &str) -> Result<Vec<f64>> {
        check_sample(raw, self.dim(), what)?;
        Ok(self.scaler.transform(raw))
    }
}
