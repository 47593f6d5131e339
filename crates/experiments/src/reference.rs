//! The thesis's published figures, hard-coded as reference data.
//!
//! Source: B. Ridge, *Learning Basic Object Affordances in a Robotic
//! System*, PhD thesis, University of Ljubljana, 2014 — Table 7.2
//! (Sec. 7.1.4, "Evaluation of various supervised feature relevance
//! determination algorithms…") and Table 7.3 ("FC1GLVQ & FC2GLVQ versus
//! SVM"). Mean correct classification rate ± standard deviation over all
//! folds and trials, in percent, transcribed from the text.

/// Thesis row names of Table 7.2, in order (SIM, IRIS, IONO, WINE, SOY, WBC).
pub const ROWS: [&str; 6] = ["SIM", "IRIS", "IONO", "WINE", "SOY", "WBC"];

/// Table 7.2: `[regime][dataset][learner] = (mean %, s.d. %)`, regimes in the
/// order of [`crate::protocol::Regime::table_7_2`], datasets as [`ROWS`],
/// learners as [`crate::protocol::LearnerKind::TABLE_7_2`].
pub const TABLE_7_2: [[[(u8, u8); 8]; 6]; 4] = [
    [
        // SIM
        [
            (53, 18),
            (64, 22),
            (54, 19),
            (69, 18),
            (37, 17),
            (63, 22),
            (51, 20),
            (70, 19),
        ],
        // IRIS
        [
            (90, 8),
            (91, 9),
            (93, 9),
            (95, 5),
            (63, 24),
            (89, 13),
            (83, 19),
            (88, 15),
        ],
        // IONO
        [(81, 8), (75, 11), (85, 6), (84, 7), (66, 13), (80, 9), (82, 7), (84, 7)],
        // WINE
        [
            (93, 6),
            (79, 13),
            (92, 9),
            (94, 6),
            (52, 19),
            (92, 8),
            (85, 14),
            (94, 7),
        ],
        // SOY
        [
            (89, 17),
            (83, 24),
            (89, 18),
            (85, 21),
            (34, 27),
            (84, 22),
            (83, 21),
            (85, 20),
        ],
        // WBC
        [(92, 4), (86, 8), (93, 4), (93, 3), (71, 19), (93, 5), (90, 10), (94, 3)],
    ],
    [
        // SIM
        [
            (79, 14),
            (79, 13),
            (77, 16),
            (87, 12),
            (38, 17),
            (96, 7),
            (90, 12),
            (94, 9),
        ],
        // IRIS
        [(92, 7), (92, 8), (95, 5), (96, 5), (47, 24), (96, 5), (91, 16), (96, 4)],
        // IONO
        [(85, 7), (80, 10), (86, 8), (85, 7), (60, 16), (90, 5), (90, 6), (89, 6)],
        // WINE
        [(95, 5), (77, 11), (95, 5), (96, 5), (42, 18), (96, 5), (97, 4), (98, 3)],
        // SOY
        [
            (99, 6),
            (97, 10),
            (100, 4),
            (98, 7),
            (33, 26),
            (97, 8),
            (97, 7),
            (96, 9),
        ],
        // WBC
        [(93, 3), (87, 7), (94, 3), (94, 3), (62, 20), (96, 3), (96, 3), (96, 2)],
    ],
    [
        // SIM
        [
            (82, 12),
            (98, 5),
            (78, 17),
            (93, 8),
            (90, 9),
            (91, 9),
            (85, 13),
            (93, 8),
        ],
        // IRIS
        [(96, 5), (96, 5), (96, 5), (96, 5), (95, 5), (95, 5), (95, 5), (96, 5)],
        // IONO
        [(87, 6), (80, 10), (88, 6), (88, 6), (90, 5), (88, 6), (89, 5), (90, 5)],
        // WINE
        [(95, 5), (86, 11), (96, 5), (96, 5), (97, 4), (97, 5), (97, 5), (97, 5)],
        // SOY
        [
            (100, 2),
            (95, 10),
            (100, 3),
            (99, 5),
            (100, 2),
            (99, 4),
            (100, 2),
            (99, 5),
        ],
        // WBC
        [(95, 3), (88, 7), (94, 3), (94, 3), (96, 3), (96, 3), (97, 3), (95, 3)],
    ],
    [
        // SIM
        [
            (84, 11),
            (86, 16),
            (87, 12),
            (91, 10),
            (90, 9),
            (97, 6),
            (90, 10),
            (96, 8),
        ],
        // IRIS
        [(96, 5), (95, 6), (96, 4), (96, 5), (96, 6), (95, 5), (97, 4), (96, 4)],
        // IONO
        [(88, 5), (82, 9), (89, 5), (88, 5), (89, 5), (90, 5), (90, 5), (91, 5)],
        // WINE
        [(96, 5), (82, 12), (97, 4), (96, 5), (97, 4), (98, 3), (98, 3), (98, 3)],
        // SOY
        [
            (100, 0),
            (94, 11),
            (99, 6),
            (98, 7),
            (100, 0),
            (98, 8),
            (99, 5),
            (99, 6),
        ],
        // WBC
        [(96, 2), (89, 5), (95, 3), (95, 3), (96, 3), (96, 3), (97, 2), (97, 2)],
    ],
];

/// Table 7.3: `[dataset] = [FC1GLVQ, FC2GLVQ, SVM]` as (mean %, s.d. %), datasets as [`ROWS`].
pub const TABLE_7_3: [[(u8, u8); 3]; 6] = [
    // SIMULATED
    [(90, 10), (96, 8), (78, 14)],
    // IRIS
    [(97, 4), (96, 4), (96, 6)],
    // IONOSPHERE
    [(90, 5), (91, 5), (94, 4)],
    // WINE
    [(98, 3), (98, 3), (98, 3)],
    // SOYBEAN
    [(99, 5), (99, 6), (100, 0)],
    // WBC
    [(97, 2), (97, 2), (98, 2)],
];

/// The dataset of this crate for each thesis row name (see [`crate::dataset::Dataset::by_name`]).
pub fn row_of(dataset: &str) -> Option<usize> {
    let d = dataset.to_ascii_lowercase();
    crate::dataset::TABLE_DATASETS
        .iter()
        .position(|n| n.to_ascii_lowercase() == d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spot_checks_against_the_text() {
        assert_eq!(TABLE_7_2[0][0][0], (53, 18)); // SIM, LVQ1, random, one epoch
        assert_eq!(TABLE_7_2[1][0][5], (96, 7)); // SIM, GRLVQ, random, 300 epochs
        assert_eq!(TABLE_7_2[3][5][7], (97, 2)); // WBC, FC2GLVQ, class means, 300 epochs
        assert_eq!(TABLE_7_3[2][2], (94, 4)); // IONOSPHERE, SVM
        assert_eq!(row_of("wdbc"), Some(5));
        assert_eq!(row_of("SIM"), Some(0));
    }
}
