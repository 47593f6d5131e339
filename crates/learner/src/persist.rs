//! Saving and loading a whole learner.
//!
//! The file is JSON: an envelope naming the format, its version, the
//! relevance rule's type and a CRC-32 of the model text, around the model
//! itself. A file of another format version, a truncated file, or one whose
//! model text was altered is an error, never a silently different model.
//! Floating-point values round-trip exactly, so a loaded learner predicts
//! and trains on bit-identically.

use std::io::{Read, Write};
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{LearnerError, Result};
use crate::learner::SelfSupervisedLearner;
use crate::relevance::RelevanceRule;

/// The `format` field of a saved learner.
pub const FORMAT: &str = "afford-learner";
/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

#[derive(Serialize)]
struct EnvelopeOut<'a> {
    format: &'a str,
    version: u32,
    relevance: &'a str,
    crc32: u32,
    model: &'a serde_json::value::RawValue,
}

#[derive(Deserialize)]
struct EnvelopeIn<'a> {
    format: String,
    version: u32,
    relevance: String,
    crc32: u32,
    #[serde(borrow)]
    model: &'a serde_json::value::RawValue,
}

fn type_name<R>() -> &'static str {
    std::any::type_name::<R>()
}

/// Writes `path` through a temporary file beside it (`write` fills it),
/// renamed into place; on any failure the temporary file is removed and
/// `path` is left as it was.
fn write_atomically(path: &Path, write: impl FnOnce(std::fs::File) -> Result<()>) -> Result<()> {
    let tmp = path.with_extension("tmp-save");
    let written = std::fs::File::create(&tmp)
        .map_err(|e| LearnerError::Save(e.to_string()))
        .and_then(write)
        .and_then(|()| std::fs::rename(&tmp, path).map_err(|e| LearnerError::Save(e.to_string())));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// The relevance rule type a saved learner was written with (the
/// `relevance` field of its file), so that a caller can choose the
/// [`SelfSupervisedLearner`] type to load it as; compare it with
/// `std::any::type_name` of the candidates. Errors name the file.
pub fn saved_relevance(path: impl AsRef<Path>) -> Result<String> {
    #[derive(Deserialize)]
    struct Head {
        format: String,
        relevance: String,
    }
    let path = path.as_ref();
    let fail = |m: String| LearnerError::Load(format!("{}: {m}", path.display()));
    let text = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
    let head: Head = serde_json::from_str(&text).map_err(|e| fail(format!("not a saved learner ({e})")))?;
    if head.format != FORMAT {
        return Err(fail(format!("format is `{}`, expected `{FORMAT}`", head.format)));
    }
    Ok(head.relevance)
}

impl<R: RelevanceRule> SelfSupervisedLearner<R> {
    /// Writes the learner to `writer`.
    pub fn save_to_writer<W: Write>(&self, mut writer: W) -> Result<()> {
        let model = serde_json::to_string(self).map_err(|e| LearnerError::Save(e.to_string()))?;
        let raw = serde_json::value::RawValue::from_string(model).map_err(|e| LearnerError::Save(e.to_string()))?;
        let env = EnvelopeOut {
            format: FORMAT,
            version: FORMAT_VERSION,
            relevance: type_name::<R>(),
            crc32: crc32fast::hash(raw.get().as_bytes()),
            model: &raw,
        };
        serde_json::to_writer(&mut writer, &env).map_err(|e| LearnerError::Save(e.to_string()))?;
        writer.write_all(b"\n").map_err(|e| LearnerError::Save(e.to_string()))?;
        writer.flush().map_err(|e| LearnerError::Save(e.to_string()))
    }

    /// Writes the learner to a file (through a temporary file beside it,
    /// renamed into place, so an interrupted save never leaves a
    /// half-written model). Missing parent folders are created. Errors name
    /// `path`; a failed save removes its temporary file and leaves an
    /// existing file at `path` as it was.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let fail = |e: &dyn std::fmt::Display| LearnerError::Save(format!("{}: {e}", path.display()));
        if path.is_dir() {
            return Err(fail(&"is a folder; give a file name such as model.json"));
        }
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| fail(&e))?;
        }
        write_atomically(path, |f| self.save_to_writer(std::io::BufWriter::new(f))).map_err(|e| match e {
            LearnerError::Save(m) => fail(&m),
            other => other,
        })
    }

    /// Reads a learner written by [`Self::save_to_writer`].
    pub fn load_from_reader<Rd: Read>(mut reader: Rd) -> Result<Self> {
        let mut text = String::new();
        reader
            .read_to_string(&mut text)
            .map_err(|e| LearnerError::Load(e.to_string()))?;
        Self::from_json(&text)
    }

    /// Reads a learner from a file; errors name the file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| LearnerError::Load(format!("{}: {e}", path.display())))?;
        Self::from_json(&text).map_err(|e| match e {
            LearnerError::Load(m) => LearnerError::Load(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    fn from_json(text: &str) -> Result<Self> {
        let env: EnvelopeIn<'_> =
            serde_json::from_str(text).map_err(|e| LearnerError::Load(format!("not a saved learner ({e})")))?;
        if env.format != FORMAT {
            return Err(LearnerError::Load(format!(
                "format is `{}`, expected `{FORMAT}`",
                env.format
            )));
        }
        if env.version != FORMAT_VERSION {
            return Err(LearnerError::Load(format!(
                "format version {} is not supported by this build (it reads version {FORMAT_VERSION})",
                env.version
            )));
        }
        if env.relevance != type_name::<R>() {
            return Err(LearnerError::Load(format!(
                "the model uses relevance rule `{}`, expected `{}`",
                env.relevance,
                type_name::<R>()
            )));
        }
        let crc = crc32fast::hash(env.model.get().as_bytes());
        if crc != env.crc32 {
            return Err(LearnerError::Load(format!(
                "checksum mismatch (stored {:08x}, computed {crc:08x}): the file is corrupted",
                env.crc32
            )));
        }
        let learner: Self =
            serde_json::from_str(env.model.get()).map_err(|e| LearnerError::Load(format!("invalid model: {e}")))?;
        learner.validate()?;
        Ok(learner)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::classify::ClassifierParams;
    use crate::learner::{LearnerKind, LearnerParams};
    use crate::synthetic::three_class_dual_view;
    use crate::view::Scaling;
    use proptest::prelude::*;

    fn learner(seed: u64, n: usize) -> SelfSupervisedLearner {
        let data = three_class_dual_view(seed);
        let mut p = LearnerParams::thesis(LearnerKind::SsGlvq, 13, 13, n as u64);
        p.input.scaling = Scaling::Online { width: 2.0 };
        p.output.scaling = Scaling::Online { width: 2.0 };
        p.seed = seed;
        let mut l = SelfSupervisedLearner::new(p).unwrap();
        for i in 0..n {
            l.partial_fit(&data.inputs[i % 99], &data.outputs[i % 99]).unwrap();
        }
        l
    }

    fn saved(l: &SelfSupervisedLearner) -> String {
        let mut buf = Vec::new();
        l.save_to_writer(&mut buf).unwrap();
        String::from_utf8(buf).unwrap()
    }

    #[test]
    fn truncated_file_is_an_error() {
        let text = saved(&learner(1, 60));
        for cut in [0, 10, text.len() / 2, text.len() - 3] {
            let e = SelfSupervisedLearner::<crate::relevance::NoRelevance>::load_from_reader(&text.as_bytes()[..cut])
                .unwrap_err();
            assert!(matches!(e, LearnerError::Load(_)), "{e}");
        }
    }

    #[test]
    fn altered_model_text_is_detected() {
        let text = saved(&learner(1, 60));
        let at = text.find("\"weights\":[").unwrap() + 11;
        let digit = text[at..].find(|c: char| c.is_ascii_digit() && c != '0').unwrap() + at;
        let mut bytes = text.into_bytes();
        bytes[digit] = if bytes[digit] == b'9' { b'8' } else { bytes[digit] + 1 };
        let e = SelfSupervisedLearner::<crate::relevance::NoRelevance>::load_from_reader(&bytes[..]).unwrap_err();
        assert!(e.to_string().contains("checksum"), "{e}");
    }

    #[test]
    fn other_versions_and_formats_are_refused() {
        let text = saved(&learner(1, 20));
        let v2 = text.replacen("\"version\":1", "\"version\":2", 1);
        let e = SelfSupervisedLearner::<crate::relevance::NoRelevance>::load_from_reader(v2.as_bytes()).unwrap_err();
        assert!(e.to_string().contains("version 2"), "{e}");
        let other = text.replacen("afford-learner", "something-else", 1);
        assert!(SelfSupervisedLearner::<crate::relevance::NoRelevance>::load_from_reader(other.as_bytes()).is_err());
        assert!(SelfSupervisedLearner::<crate::relevance::NoRelevance>::load_from_reader("{}".as_bytes()).is_err());
    }

    #[test]
    fn load_error_names_the_file() {
        let dir = std::env::temp_dir().join(format!("afford-persist-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("model.json");
        std::fs::write(&path, "not json").unwrap();
        let e = SelfSupervisedLearner::<crate::relevance::NoRelevance>::load(&path).unwrap_err();
        assert!(e.to_string().contains("model.json"), "{e}");
        let missing =
            SelfSupervisedLearner::<crate::relevance::NoRelevance>::load(dir.join("absent.json")).unwrap_err();
        assert!(missing.to_string().contains("absent.json"), "{missing}");
        // saving: a missing parent folder is made; a folder as the path is
        // an error naming it, and no temporary file is left behind
        let l = SelfSupervisedLearner::<crate::relevance::NoRelevance>::new(LearnerParams::thesis(
            LearnerKind::SsSom,
            2,
            2,
            10,
        ))
        .unwrap();
        let nested = dir.join("runs").join("a").join("model.json");
        l.save(&nested).unwrap();
        assert!(nested.exists());
        let e = l.save(&dir).unwrap_err().to_string();
        assert!(e.contains(&dir.display().to_string()) && e.contains("folder"), "{e}");
        // a write that fails half-way leaves no temporary file and the old file as it was
        let e = write_atomically(&nested, |mut f| {
            f.write_all(b"half a model").unwrap();
            Err(LearnerError::Save("disk full".into()))
        })
        .unwrap_err();
        assert!(e.to_string().contains("disk full"), "{e}");
        assert!(!nested.with_extension("tmp-save").exists());
        assert!(SelfSupervisedLearner::<crate::relevance::NoRelevance>::load(&nested).is_ok());
        // the relevance rule a file was saved with, before loading it
        assert_eq!(
            saved_relevance(&nested).unwrap(),
            std::any::type_name::<crate::relevance::NoRelevance>()
        );
        let e = saved_relevance(&path).unwrap_err().to_string();
        assert!(e.contains("model.json") && e.contains("not a saved learner"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(12))]
        #[test]
        fn a_loaded_learner_predicts_and_trains_identically(seed in 0u64..1000, n in 10usize..150) {
            let l = learner(seed, n);
            let back = SelfSupervisedLearner::<crate::relevance::NoRelevance>::load_from_reader(saved(&l).as_bytes()).unwrap();
            prop_assert_eq!(serde_json::to_string(&l).unwrap(), serde_json::to_string(&back).unwrap());
            let data = three_class_dual_view(seed + 1);
            let (ca, cb) = (l.classifier(ClassifierParams::default()).unwrap(), back.classifier(ClassifierParams::default()).unwrap());
            for x in data.inputs.iter().take(20) {
                prop_assert_eq!(ca.predict(x).unwrap(), cb.predict(x).unwrap());
            }
            let (mut a, mut b) = (l, back);
            for i in 0..10 {
                a.partial_fit(&data.inputs[i], &data.outputs[i]).unwrap();
                b.partial_fit(&data.inputs[i], &data.outputs[i]).unwrap();
            }
            prop_assert_eq!(serde_json::to_string(&a).unwrap(), serde_json::to_string(&b).unwrap());
        }
    }
}
