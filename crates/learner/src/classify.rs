//! Cross-view classification (Algorithm 4) and regression (Algorithm 3):
//! meta-clustering of the output codebook (Sec. 4.2.2.1), class projection
//! (Eq. 4.33), class posteriors and labels of the input prototypes
//! (Eqs. 4.34–4.36) and prototype culling (Eq. 4.37).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::codebook::{check_sample, Codebook};
use crate::discovery::{above_mean_winners, output_feature_mask};
use crate::error::{LearnerError, Result};
use crate::learner::SelfSupervisedLearner;
use crate::meta::{meta_cluster, meta_cluster_weighted, MetaClustering};
use crate::relevance::RelevanceRule;
use crate::scaling::Scaler;

/// Which output prototypes take part in meta-clustering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ClusterOn {
    /// Every prototype of the output codebook, as Sec. 4.2.2.1 describes.
    All,
    /// Only prototypes that have won at least one training sample. SOM
    /// prototypes that never win sit between the data's modes and blur the
    /// cluster structure the validity indices vote on (notes.md's caution
    /// on `k*`); the others are then assigned to the nearest meta-cluster
    /// centroid. Falls back to [`ClusterOn::All`] when fewer than three
    /// prototypes have won.
    Winners,
    /// Only prototypes whose win count is at least the mean win count (a
    /// share of the data of at least `1/M`), the "above the average"
    /// threshold of Eq. 4.37 and Sec. 5.3.2.1 applied to wins
    /// ([`crate::discovery::above_mean_winners`]). Removes the low-win
    /// prototypes that bridge close classes. Falls back to
    /// [`ClusterOn::Winners`], then [`ClusterOn::All`], when fewer than
    /// three prototypes qualify.
    AboveMeanWins,
}

/// How much each meta-clustered output prototype counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ClusterWeights {
    /// Every prototype counts once, as Sec. 4.2.2.1 describes.
    #[default]
    Equal,
    /// Not in the thesis: each prototype counts as many times as it won a
    /// training sample (the win counts [`ClusterOn`] reads), so the
    /// meta-clustering sees the training samples as the codebook quantises
    /// them ([`crate::meta::meta_cluster_weighted`]); the author's
    /// implementation weights its k-means by activations. Prototypes that
    /// never won are left out of the clustering (as under
    /// [`ClusterOn::Winners`]) and take the nearest meta-cluster.
    Wins,
}

/// Which output features the meta-clustering sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum OutputFeatures {
    /// The output view's own metric `λ` (all features, unless `λ` was
    /// changed), as Sec. 4.2.2.1 describes.
    Metric,
    /// Sec. 5.3.2.1: only the features whose histogram-partition relevance
    /// (weighted by prototype wins) exceeds the mean relevance
    /// ([`crate::discovery::output_feature_mask`]). The classifier's
    /// output codebook then uses this selection as its metric, so
    /// [`CrossViewClassifier::output_cluster`] places samples by the same
    /// features the clusters were found on.
    Relevant,
}

/// The threshold `ε` of Eq. 4.37 that decides which input prototypes are
/// culled. The thesis takes ε to be "the mean class cluster posterior
/// probability" (Sec. 4.2.2.4).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CullThreshold {
    /// A population threshold, as the author's published code computes it:
    /// each prototype's margin `P_best − Σ_{l ≠ best} P_l` (its largest class
    /// posterior minus the others) is compared with the mean margin over
    /// all prototypes that have a projection, and those below the mean are
    /// culled. A class whose every prototype would be culled keeps them
    /// all, so no class is left without a prototype ([`cull`]).
    #[default]
    PopulationMargin,
    /// ε the mean of the prototype's *own* class posteriors, the project's
    /// earlier reading. Its posteriors sum to 1, so ε = 1/k* and only an
    /// exactly uniform row is culled: in practice nothing is.
    OwnMean,
}

impl CullThreshold {
    /// The name used on the command line and in results.
    pub fn name(self) -> &'static str {
        match self {
            CullThreshold::PopulationMargin => "population-margin",
            CullThreshold::OwnMean => "own-mean",
        }
    }

    /// Parses [`Self::name`].
    pub fn parse(s: &str) -> Result<CullThreshold> {
        match s.trim().to_ascii_lowercase().as_str() {
            "population-margin" => Ok(CullThreshold::PopulationMargin),
            "own-mean" => Ok(CullThreshold::OwnMean),
            _ => Err(LearnerError::invalid(
                "cull_threshold",
                s,
                "`population-margin` or `own-mean`",
            )),
        }
    }
}

/// Eq. 4.37: which of `trained.len()` input prototypes are culled, given
/// their class posteriors (`k` per prototype, row-major) and which of them
/// have a Hebbian projection at all (the others are always culled).
///
/// ```
/// use afford_learner::classify::{cull, CullThreshold};
/// // Two clear prototypes of class 0 and 1, and an ambiguous one.
/// let posteriors = [0.95, 0.05, 0.1, 0.9, 0.55, 0.45];
/// let culled = cull(&posteriors, &[true; 3], 2, CullThreshold::PopulationMargin);
/// assert_eq!(culled, vec![false, false, true]);
/// // The earlier reading culls nothing.
/// assert_eq!(cull(&posteriors, &[true; 3], 2, CullThreshold::OwnMean), vec![false; 3]);
/// ```
pub fn cull(posteriors: &[f64], trained: &[bool], k: usize, threshold: CullThreshold) -> Vec<bool> {
    let m = trained.len();
    let row = |i: usize| &posteriors[i * k..(i + 1) * k];
    let best = |i: usize| row(i).iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    match threshold {
        CullThreshold::OwnMean => (0..m)
            .map(|i| {
                if !trained[i] {
                    return true;
                }
                let eps = row(i).iter().sum::<f64>() / k as f64;
                let b = best(i);
                b <= eps || b.is_nan()
            })
            .collect(),
        CullThreshold::PopulationMargin => {
            let margin = |i: usize| {
                let b = best(i);
                b - (row(i).iter().sum::<f64>() - b)
            };
            let known: Vec<usize> = (0..m).filter(|&i| trained[i] && !margin(i).is_nan()).collect();
            let mut culled = vec![true; m];
            if known.is_empty() {
                return culled;
            }
            let eps = known.iter().map(|&i| margin(i)).sum::<f64>() / known.len() as f64;
            for &i in &known {
                culled[i] = margin(i) < eps;
            }
            // A class left with no prototype keeps all of its own.
            for class in 0..k {
                let labelled: Vec<usize> = known.iter().copied().filter(|&i| argmax(row(i)) == class).collect();
                if labelled.iter().all(|&i| culled[i]) {
                    for i in labelled {
                        culled[i] = false;
                    }
                }
            }
            culled
        }
    }
}

/// Options of Algorithm 4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClassifierParams {
    /// Prototype culling (PC, Sec. 4.2.2.4): classify with the nearest
    /// non-culled prototype instead of a culled BMU.
    pub culling: bool,
    /// Which output prototypes are meta-clustered.
    pub cluster_on: ClusterOn,
    /// Which output features are meta-clustered. Missing in classifiers
    /// saved before this option existed; they load with
    /// [`OutputFeatures::Metric`], what they were built with.
    #[serde(default = "features_before_the_option")]
    pub output_features: OutputFeatures,
    /// Which prototypes Eq. 4.37 culls ([`CullThreshold`]). Classifiers
    /// saved before this option existed load with
    /// [`CullThreshold::OwnMean`], what they were built with.
    #[serde(default = "threshold_before_the_option")]
    pub cull_threshold: CullThreshold,
    /// How much each clustered prototype counts ([`ClusterWeights`]);
    /// classifiers saved before this option load with
    /// [`ClusterWeights::Equal`], what they were built with.
    #[serde(default)]
    pub cluster_weights: ClusterWeights,
}

fn features_before_the_option() -> OutputFeatures {
    OutputFeatures::Metric
}

fn threshold_before_the_option() -> CullThreshold {
    CullThreshold::OwnMean
}

impl Default for ClassifierParams {
    /// No culling, [`ClusterOn::AboveMeanWins`] and
    /// [`OutputFeatures::Relevant`]: meta-cluster the prototypes that hold
    /// at least an average share of the data, on the output features that
    /// Sec. 5.3.2.1 selects. Of the classification-time options measured in
    /// `docs/kstar.md` this is the only one that keeps the true `k` on the
    /// 2- and 5-class sets and raises `k* = 3` on the three-class set after
    /// 100 epochs; after 2 epochs it still finds 2 there.
    fn default() -> Self {
        ClassifierParams {
            culling: false,
            cluster_on: ClusterOn::AboveMeanWins,
            output_features: OutputFeatures::Relevant,
            cull_threshold: CullThreshold::PopulationMargin,
            cluster_weights: ClusterWeights::Equal,
        }
    }
}

/// The answer of Algorithm 4 for one input sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// The predicted class cluster `V^l` (index into `0..k*`), or `None`
    /// when the classifying prototype has no Hebbian projection (or, with
    /// culling, every prototype is culled).
    pub class: Option<usize>,
    /// `P(V^l | w)` for `l = 1..k*` of the classifying prototype, when known.
    pub posteriors: Option<Vec<f64>>,
    /// The input-view BMU `w^c`.
    pub bmu: usize,
    /// Whether `w^c` is culled by Eq. 4.37.
    pub bmu_culled: bool,
    /// The prototype whose label was used (the BMU, or with culling the
    /// nearest non-culled prototype).
    pub prototype: Option<usize>,
}

/// A snapshot of a trained learner ready to classify: the output
/// meta-clustering, the class posteriors and labels of every input
/// prototype, and copies of both views' codebooks and scalers. Building it
/// runs the meta-clustering once (Alg. 4 step 4); every prediction after
/// that is a nearest-neighbour search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CrossViewClassifier {
    params: ClassifierParams,
    input_scaler: Scaler,
    input: Codebook,
    output_scaler: Scaler,
    output: Codebook,
    meta: MetaClustering,
    output_cluster: Vec<usize>,
    k: usize,
    posteriors: Vec<f64>,
    trained: Vec<bool>,
    culled: Vec<bool>,
}

/// Output prototypes as points for meta-clustering: each dimension scaled
/// by `√λ_l` so that Euclidean geometry matches the view's metric.
fn weighted_points(cb: &Codebook, members: &[usize]) -> Vec<f64> {
    let sq: Vec<f64> = cb.relevances().iter().map(|l| l.sqrt()).collect();
    members
        .iter()
        .flat_map(|&j| cb.prototype(j).iter().zip(&sq).map(|(w, s)| w * s))
        .collect()
}

impl<R: RelevanceRule> SelfSupervisedLearner<R> {
    /// Algorithm 4, step 4 onwards: meta-clusters the output codebook and
    /// labels the input prototypes. Deterministic for a given model.
    pub fn classifier(&self, params: ClassifierParams) -> Result<CrossViewClassifier> {
        self.classifier_with_wins(params, self.output_window_wins())
    }

    /// [`Self::classifier`] with the output prototypes' win counts given
    /// instead of the codebook's cumulative ones, e.g. the wins of the last
    /// training window ([`crate::discovery::OutputRelevanceFeedback::window_wins`]):
    /// they decide [`ClusterOn`] membership and weight the feature
    /// selection of [`OutputFeatures::Relevant`].
    pub fn classifier_with_wins(&self, params: ClassifierParams, wins: &[u64]) -> Result<CrossViewClassifier> {
        let mut out = self.output().codebook().clone();
        let mv = out.len();
        if wins.len() != mv {
            return Err(LearnerError::DimensionMismatch {
                what: "output win counts".into(),
                expected: mv,
                got: wins.len(),
            });
        }
        if params.output_features == OutputFeatures::Relevant {
            // Sec. 5.3.2.1: cluster on the selected features only.
            let mask = output_feature_mask(&out, wins);
            out.set_relevances(&mask)?;
        }
        let winners: Vec<usize> = (0..mv).filter(|&j| wins[j] > 0).collect();
        let mut members: Vec<usize> = match params.cluster_on {
            ClusterOn::All => (0..mv).collect(),
            ClusterOn::Winners => winners.clone(),
            ClusterOn::AboveMeanWins => {
                let m = above_mean_winners(wins);
                if m.len() < 3 {
                    winners.clone()
                } else {
                    m
                }
            }
        };
        if params.cluster_weights == ClusterWeights::Wins {
            members.retain(|&j| wins[j] > 0);
        }
        if members.len() < 3 {
            members = (0..mv).collect();
        }
        let out = &out;
        let points = weighted_points(out, &members);
        let mut rng = ChaCha8Rng::seed_from_u64(self.meta_seed());
        let meta = match params.cluster_weights {
            ClusterWeights::Equal => meta_cluster(&points, out.dim(), &self.params().meta, &mut rng)?,
            ClusterWeights::Wins => {
                // A member without a win (the fallback to every prototype)
                // still counts once.
                let w: Vec<f64> = members.iter().map(|&j| wins[j].max(1) as f64).collect();
                meta_cluster_weighted(&points, &w, out.dim(), &self.params().meta, &mut rng)?
            }
        };
        let k = meta.k_star;
        let all_points = weighted_points(out, &(0..mv).collect::<Vec<_>>());
        let mut output_cluster: Vec<usize> = (0..mv)
            .map(|j| {
                meta.clustering
                    .nearest_centroid(&all_points[j * out.dim()..(j + 1) * out.dim()])
            })
            .collect();
        for (pos, &j) in members.iter().enumerate() {
            output_cluster[j] = meta.clustering.assignments[pos];
        }

        // Eqs. 4.33–4.35 (P(w^i) is a constant factor per prototype and is
        // dropped so that the posteriors of a prototype sum to 1).
        let h = self.hebbian();
        let mw = h.rows();
        let mut posteriors = vec![0.0; mw * k];
        let mut trained = vec![false; mw];
        let mut proj = vec![0.0; mv];
        for i in 0..mw {
            if !h.projection_into(i, &mut proj) {
                continue;
            }
            trained[i] = true;
            let row = &mut posteriors[i * k..(i + 1) * k];
            for (j, &p) in proj.iter().enumerate() {
                row[output_cluster[j]] += p;
            }
        }
        // Eq. 4.37.
        let culled = cull(&posteriors, &trained, k, params.cull_threshold);
        Ok(CrossViewClassifier {
            params,
            input_scaler: self.input().scaler().clone(),
            input: self.input().codebook().clone(),
            output_scaler: self.output().scaler().clone(),
            output: out.clone(),
            meta,
            output_cluster,
            k,
            posteriors,
            trained,
            culled,
        })
    }

    /// Algorithm 3: the output prototype with the largest Hebbian posterior
    /// given the input BMU, in the output view's feature units. `None` when
    /// the BMU has no projection yet.
    pub fn regress(&self, x: &[f64]) -> Result<Option<Vec<f64>>> {
        let xs = self.input().scale(x, "input-view sample")?;
        let (bmu, _) = self.input().codebook().bmu(&xs);
        let Some(p) = self.hebbian().projection(bmu) else {
            return Ok(None);
        };
        let mut best = 0;
        for (j, &v) in p.iter().enumerate() {
            if v > p[best] {
                best = j;
            }
        }
        Ok(Some(
            self.output().scaler().inverse(self.output().codebook().prototype(best)),
        ))
    }
}

impl CrossViewClassifier {
    /// The number of discovered classes `k*` (Eq. 4.32).
    pub fn k_star(&self) -> usize {
        self.k
    }

    /// The meta-clustering result: candidates, index values, votes.
    pub fn meta_clustering(&self) -> &MetaClustering {
        &self.meta
    }

    /// The class cluster of every output prototype.
    pub fn output_clusters(&self) -> &[usize] {
        &self.output_cluster
    }

    /// `P(V^l | w^i)` for `l = 1..k*`, or `None` for a prototype without a
    /// Hebbian projection.
    pub fn posteriors(&self, i: usize) -> Option<&[f64]> {
        self.trained[i].then(|| &self.posteriors[i * self.k..(i + 1) * self.k])
    }

    /// `L(w^i)` of Eq. 4.36 (`None` without a projection).
    pub fn label(&self, i: usize) -> Option<usize> {
        self.posteriors(i).map(argmax)
    }

    /// Eq. 4.37 under [`ClassifierParams::cull_threshold`] ([`cull`]):
    /// which prototypes are culled (always those without a projection).
    pub fn culled(&self) -> &[bool] {
        &self.culled
    }

    /// The input codebook as classified with (its `λ` may be replaced).
    pub fn input_codebook(&self) -> &Codebook {
        &self.input
    }

    /// The output codebook snapshot.
    pub fn output_codebook(&self) -> &Codebook {
        &self.output
    }

    /// Replaces the input metric's `λ` used to find the BMU — feature
    /// relevance at classification time (FRC, Sec. 5.3.2).
    pub fn set_input_relevances(&mut self, lambda: &[f64]) -> Result<()> {
        self.input.set_relevances(lambda)
    }

    /// Turns prototype culling (PC, Sec. 4.2.2.4) on or off. The
    /// meta-clustering and the culled set do not depend on it, so one
    /// classifier can be scored with and without PC.
    pub fn set_culling(&mut self, on: bool) {
        self.params.culling = on;
    }

    /// Whether prototype culling is on.
    pub fn params(&self) -> ClassifierParams {
        self.params
    }

    /// Algorithm 4 steps 6–11 for one raw input-view sample.
    pub fn predict(&self, x: &[f64]) -> Result<Prediction> {
        check_sample(x, self.input.dim(), "input-view sample")?;
        let xs = self.input_scaler.transform(x);
        let (bmu, _) = self.input.bmu(&xs);
        let bmu_culled = self.culled[bmu];
        let prototype = if self.params.culling && bmu_culled {
            let mut best: Option<(usize, f64)> = None;
            for i in 0..self.input.len() {
                if !self.culled[i] {
                    let d = self.input.distance(&xs, i);
                    if best.is_none_or(|(_, b)| d < b) {
                        best = Some((i, d));
                    }
                }
            }
            best.map(|b| b.0)
        } else {
            Some(bmu)
        };
        let posteriors = prototype.and_then(|p| self.posteriors(p)).map(|p| p.to_vec());
        let class = posteriors.as_deref().map(argmax);
        Ok(Prediction {
            class,
            posteriors,
            bmu,
            bmu_culled,
            prototype,
        })
    }

    /// The class cluster an output-view sample falls in: the cluster of its
    /// nearest output prototype (Sec. 7.2.2).
    pub fn output_cluster(&self, y: &[f64]) -> Result<usize> {
        check_sample(y, self.output.dim(), "output-view sample")?;
        let ys = self.output_scaler.transform(y);
        Ok(self.output_cluster[self.output.bmu(&ys).0])
    }

    /// Checks that an input of this many features can be classified.
    pub fn input_dim(&self) -> usize {
        self.input.dim()
    }

    /// Number of output-view features.
    pub fn output_dim(&self) -> usize {
        self.output.dim()
    }
}

fn argmax(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > v[best] {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discovery::OutputRelevanceFeedback;
    use crate::learner::{LearnerKind, LearnerParams};
    use crate::scaling::MinMaxScaler;
    use crate::synthetic::{three_class_dual_view, three_class_noise_variances, DualViewData};
    use crate::view::Scaling;
    use rand_distr::{Distribution, Normal};

    /// The recipe of Sec. 7.2.1.1 with two classes: output centres (0.25,
    /// 0.25) and (0.75, 0.75), input centres (0.25, 0.75) and (0.75, 0.25).
    fn two_blobs(seed: u64) -> DualViewData {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let core = Normal::new(0.0, 0.0005f64.sqrt()).unwrap();
        let noise: Vec<Normal<f64>> = three_class_noise_variances()
            .iter()
            .map(|v| Normal::new(0.0, v.sqrt()).unwrap())
            .collect();
        let mut view = |c: [f64; 2]| {
            let x1 = c[0] + core.sample(&mut rng);
            let mut v = vec![x1, c[1] + core.sample(&mut rng)];
            v.extend(noise.iter().map(|n| x1 + n.sample(&mut rng)));
            v
        };
        let mut d = DualViewData {
            inputs: Vec::new(),
            outputs: Vec::new(),
            labels: Vec::new(),
        };
        for (class, (i, o)) in [([0.25, 0.75], [0.25, 0.25]), ([0.75, 0.25], [0.75, 0.75])]
            .into_iter()
            .enumerate()
        {
            for _ in 0..33 {
                d.inputs.push(view(i));
                d.outputs.push(view(o));
                d.labels.push(class);
            }
        }
        d
    }

    /// Trains an SSLVQ learner for `epochs` on `data` (in a seeded shuffled
    /// order), with or without soft output-relevance feedback every epoch;
    /// returns the learner and the output wins the classifier should use.
    fn train(data: &DualViewData, epochs: usize, seed: u64, feedback: bool) -> (SelfSupervisedLearner, Vec<u64>) {
        use rand::seq::SliceRandom;
        let planned = (epochs * data.len()) as u64;
        let mut p = LearnerParams::thesis(LearnerKind::SsLvq, 13, 13, planned);
        p.input.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.inputs).unwrap());
        p.output.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.outputs).unwrap());
        p.seed = seed;
        let mut l = SelfSupervisedLearner::new(p).unwrap();
        let mut order: Vec<usize> = (0..data.len()).collect();
        order.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
        let mut fb = OutputRelevanceFeedback::new(data.len() as u64, l.output().codebook().len())
            .unwrap()
            .without_running_mean()
            .with_soft_weights();
        for _ in 0..epochs {
            for &i in &order {
                if feedback {
                    fb.partial_fit(&mut l, &data.inputs[i], &data.outputs[i]).unwrap();
                } else {
                    l.partial_fit(&data.inputs[i], &data.outputs[i]).unwrap();
                }
            }
        }
        let wins = if feedback {
            fb.window_wins().to_vec()
        } else {
            l.output().codebook().wins().to_vec()
        };
        (l, wins)
    }

    #[test]
    fn culling_culls_the_ambiguous_keeps_the_clear_and_never_empties_a_class() {
        // Four prototypes, k = 3: two clear ones of class 0, an ambiguous
        // one of class 1, one without a projection. Class 1's only
        // prototype is below the mean margin, so it is kept.
        let p = [0.9, 0.05, 0.05, 0.8, 0.1, 0.1, 0.3, 0.4, 0.3, 0.0, 0.0, 0.0];
        let trained = [true, true, true, false];
        let c = cull(&p, &trained, 3, CullThreshold::PopulationMargin);
        assert_eq!(c, vec![false, false, false, true]);
        // A second, clear prototype of class 1 lets the ambiguous one go.
        let p = [0.9, 0.05, 0.05, 0.1, 0.85, 0.05, 0.3, 0.4, 0.3, 0.0, 0.0, 0.0];
        let c = cull(&p, &trained, 3, CullThreshold::PopulationMargin);
        assert_eq!(c, vec![false, false, true, true]);
        // The earlier reading keeps every row that is not exactly uniform.
        let c = cull(&p, &trained, 3, CullThreshold::OwnMean);
        assert_eq!(c, vec![false, false, false, true]);
        assert_eq!(cull(&[1.0 / 3.0; 3], &[true], 3, CullThreshold::OwnMean), vec![true]);
        // Nothing trained: everything culled, no panic.
        assert_eq!(
            cull(&[0.0; 4], &[false; 2], 2, CullThreshold::PopulationMargin),
            vec![true; 2]
        );
        for t in [CullThreshold::PopulationMargin, CullThreshold::OwnMean] {
            assert_eq!(CullThreshold::parse(t.name()).unwrap(), t);
        }
        assert!(CullThreshold::parse("mean")
            .unwrap_err()
            .to_string()
            .contains("cull_threshold"));
    }

    /// A trained learner's classifier culls some prototypes under the
    /// population threshold, and none that leaves a discovered class
    /// without a prototype.
    #[test]
    fn a_trained_classifier_culls_and_keeps_every_class() {
        let data = three_class_dual_view(2);
        let (l, wins) = train(&data, 20, 2, true);
        let c = l.classifier_with_wins(ClassifierParams::default(), &wins).unwrap();
        let trained: Vec<usize> = (0..c.input_codebook().len())
            .filter(|&i| c.posteriors(i).is_some())
            .collect();
        let culled = trained.iter().filter(|&&i| c.culled()[i]).count();
        assert!(
            culled > 0 && culled < trained.len(),
            "culled {culled} of {}",
            trained.len()
        );
        let labels: std::collections::BTreeSet<usize> = trained.iter().filter_map(|&i| c.label(i)).collect();
        for class in labels {
            assert!(
                trained.iter().any(|&i| !c.culled()[i] && c.label(i) == Some(class)),
                "class {class} has no prototype left"
            );
        }
    }

    #[test]
    fn two_blobs_give_two_classes_under_every_option() {
        for seed in 1..=3 {
            let (l, wins) = train(&two_blobs(seed), 2, seed, false);
            for cluster_on in [ClusterOn::All, ClusterOn::Winners, ClusterOn::AboveMeanWins] {
                let c = l
                    .classifier(ClassifierParams {
                        cluster_on,
                        ..Default::default()
                    })
                    .unwrap();
                assert_eq!(c.k_star(), 2, "seed {seed} {cluster_on:?}");
            }
            let c = l
                .classifier_with_wins(
                    ClassifierParams {
                        cluster_on: ClusterOn::AboveMeanWins,
                        output_features: OutputFeatures::Relevant,
                        culling: false,
                        cull_threshold: CullThreshold::PopulationMargin,
                        cluster_weights: ClusterWeights::Equal,
                    },
                    &wins,
                )
                .unwrap();
            assert_eq!(c.k_star(), 2, "seed {seed} (a)+(c)");
        }
    }

    /// The recommended setting of `docs/kstar.md` (soft output relevance fed
    /// back every epoch, the default classifier on the last epoch's wins)
    /// recovers the three classes after 100 epochs.
    #[test]
    fn three_class_with_feedback_recovers_three_after_100_epochs() {
        for seed in 1..=3 {
            let data = three_class_dual_view(seed);
            let (l, wins) = train(&data, 100, seed, true);
            let c = l.classifier_with_wins(ClassifierParams::default(), &wins).unwrap();
            assert_eq!(c.k_star(), 3, "seed {seed}: {:?}", c.meta_clustering().votes);
        }
    }

    #[test]
    fn relevant_features_snapshot_the_selection_as_output_metric() {
        let data = three_class_dual_view(1);
        let (l, wins) = train(&data, 2, 1, false);
        let c = l
            .classifier(ClassifierParams {
                output_features: OutputFeatures::Relevant,
                ..Default::default()
            })
            .unwrap();
        let lam = c.output_codebook().relevances();
        assert!(lam
            .iter()
            .all(|&v| v == 0.0 || (v - lam.iter().cloned().fold(0.0, f64::max)).abs() < 1e-12));
        assert!(lam[0] > 0.0 || lam[1] > 0.0, "{lam:?}");
        assert_eq!(
            l.output().codebook().relevances()[5],
            1.0,
            "learner untouched (plain Euclidean metric)"
        );
        assert!(l.classifier_with_wins(ClassifierParams::default(), &wins[..3]).is_err());
    }
}
