//! Numeric tables from CSV files with a header row, and column selection
//! by name or index. Errors name the file, line and column.

use std::path::Path;

use thiserror::Error;

/// What can go wrong reading or selecting data.
#[derive(Debug, Error)]
pub enum DataError {
    /// The file could not be opened or read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        message: String,
    },
    /// A row has a different number of cells than the header.
    #[error("{path}:{line}: row has {got} cells, the header has {expected}")]
    Ragged {
        /// The file.
        path: String,
        /// 1-based line number.
        line: u64,
        /// Cells in the header.
        expected: usize,
        /// Cells in the row.
        got: usize,
    },
    /// A cell that should be numeric is not.
    #[error("{path}:{line}: column `{column}` (#{index}): cannot read `{cell}` as a number")]
    NotNumeric {
        /// The file.
        path: String,
        /// 1-based line number.
        line: u64,
        /// Column header.
        column: String,
        /// 0-based column index.
        index: usize,
        /// The cell's text.
        cell: String,
    },
    /// A numeric cell whose value is beyond the range of a 64-bit float
    /// (magnitude above about 1.8e308, e.g. `1e400`).
    #[error(
        "{path}:{line}: column `{column}` (#{index}): `{cell}` is out of range for a 64-bit float \
         (largest magnitude is about 1.8e308)"
    )]
    OutOfRange {
        /// The file.
        path: String,
        /// 1-based line number.
        line: u64,
        /// Column header.
        column: String,
        /// 0-based column index.
        index: usize,
        /// The cell's text.
        cell: String,
    },
    /// A column reference matches no column.
    #[error("{path}: no column `{reference}`; columns are: {available}")]
    NoSuchColumn {
        /// The file.
        path: String,
        /// The reference as given.
        reference: String,
        /// The header, comma-separated.
        available: String,
    },
    /// An empty column reference. An unnamed (empty) header cell is never
    /// selected by it; such a column has only its index.
    #[error(
        "{path}: empty column reference; name a column or give its 0-based index \
         (an unnamed column has only its index)"
    )]
    EmptyColumn {
        /// The file.
        path: String,
    },
    /// A column range with an empty start or end (`..b`, `a..`, `-3`, `3-`).
    #[error(
        "{path}: column range `{reference}` has no {}; a range needs both ends (`a..b`, `3-7`)",
        missing_ends(*.no_start, *.no_end)
    )]
    OpenRange {
        /// The file.
        path: String,
        /// The range as given.
        reference: String,
        /// Whether the start is empty.
        no_start: bool,
        /// Whether the end is empty.
        no_end: bool,
    },
    /// A column range whose end comes before its start (`O9a..O1a`, `5-3`).
    #[error(
        "{path}: column range `{reference}` is reversed: its end `{end}` (#{end_index}) comes before \
         its start `{start}` (#{start_index})"
    )]
    ReversedRange {
        /// The file.
        path: String,
        /// The range as given.
        reference: String,
        /// The start as given.
        start: String,
        /// The start's 0-based column index.
        start_index: usize,
        /// The end as given.
        end: String,
        /// The end's 0-based column index.
        end_index: usize,
    },
    /// A problem on one line of the file: a header naming a column twice,
    /// an empty label, text that is not valid UTF-8.
    #[error("{path}:{line}: {message}")]
    AtLine {
        /// The file.
        path: String,
        /// 1-based line number (the header is line 1).
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// The file is malformed in another way (e.g. no header, no rows).
    #[error("{path}: {message}")]
    Malformed {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// A CSV file read into memory as text cells, with its header.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    source: String,
    headers: Vec<String>,
    rows: Vec<Vec<String>>,
    lines: Vec<u64>,
}

/// Columns chosen by a comma-separated list of names, 0-based indices
/// and inclusive ranges (`a..b` or `a-b`); a name that matches a header
/// wins over reading it as an index (see [`Table::columns`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnSelection(pub String);

impl Table {
    /// Reads a CSV file whose first row is the header.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, DataError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| DataError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_bytes(&bytes, path.display().to_string())
    }

    /// Reads CSV text from any reader; `source` names it in errors.
    pub fn from_reader<R: std::io::Read>(mut reader: R, source: impl Into<String>) -> Result<Self, DataError> {
        let source = source.into();
        let mut bytes = Vec::new();
        reader.read_to_end(&mut bytes).map_err(|e| DataError::Io {
            path: source.clone(),
            message: e.to_string(),
        })?;
        Self::from_bytes(&bytes, source)
    }

    /// Reads CSV text already in memory; `source` names it in errors. Not
    /// generic, so the parser is compiled once, in this crate, rather than
    /// in every crate that reads a table.
    pub fn from_bytes(bytes: &[u8], source: String) -> Result<Self, DataError> {
        let mut index = LineIndex::new(bytes);
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(bytes);
        let header = rdr.headers().map_err(|e| csv_error(&source, e, None, &mut index))?;
        let header_line = header.position().map_or(1, |p| index.line_of(p));
        let headers: Vec<String> = header.iter().map(str::to_string).collect();
        if headers.is_empty() || headers.iter().all(String::is_empty) {
            return Err(DataError::Malformed {
                path: source,
                message: "no header row".into(),
            });
        }
        // A file separated by another character reads as one wide column.
        if let [only] = headers.as_slice() {
            if let Some(sep) = [';', '\t', '|'].into_iter().find(|&c| only.contains(c)) {
                return Err(DataError::AtLine {
                    path: source,
                    line: header_line,
                    message: format!(
                        "the header is one column `{only}`: is the file separated by {sep:?}? \
                         afford reads comma-separated files"
                    ),
                });
            }
        }
        let mut seen = std::collections::HashMap::new();
        for (i, h) in headers.iter().enumerate() {
            // Unnamed columns cannot be selected by name, so they may repeat.
            if h.is_empty() {
                continue;
            }
            if let Some(first) = seen.insert(h.as_str(), i) {
                return Err(DataError::AtLine {
                    path: source,
                    line: header_line,
                    message: format!(
                        "the header names column `{h}` twice, as columns #{first} and #{i}; \
                         column names must be unique"
                    ),
                });
            }
        }
        let mut rows = Vec::new();
        let mut lines = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(|e| csv_error(&source, e, Some(&headers), &mut index))?;
            let line = rec.position().map_or(0, |p| index.line_of(p));
            if rec.len() == 1 && rec.get(0) == Some("") {
                continue; // blank line
            }
            if rec.len() != headers.len() {
                return Err(DataError::Ragged {
                    path: source,
                    line,
                    expected: headers.len(),
                    got: rec.len(),
                });
            }
            rows.push(rec.iter().map(str::to_string).collect());
            lines.push(line);
        }
        if rows.is_empty() {
            return Err(DataError::Malformed {
                path: source,
                message: "no data rows after the header".into(),
            });
        }
        Ok(Table {
            source,
            headers,
            rows,
            lines,
        })
    }

    /// Where the table came from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Column headers.
    pub fn headers(&self) -> &[String] {
        &self.headers
    }

    /// The file line (1-based; the header is line 1) of each data row.
    pub fn lines(&self) -> &[u64] {
        &self.lines
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are no rows (never true for a table that was read).
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    fn no_such(&self, reference: &str) -> DataError {
        DataError::NoSuchColumn {
            path: self.source.clone(),
            reference: reference.into(),
            available: self.headers.join(", "),
        }
    }

    /// Resolves one column reference: a header name or, if no header has
    /// that name, a 0-based index. Names come first: with the header
    /// `2,0,1`, the reference `0` is the column *named* "0" (index 1).
    /// An empty reference is an error, not a match for an unnamed column.
    pub fn column(&self, reference: &str) -> Result<usize, DataError> {
        let r = reference.trim();
        if r.is_empty() {
            return Err(DataError::EmptyColumn {
                path: self.source.clone(),
            });
        }
        if let Some(i) = self.headers.iter().position(|h| h == r) {
            return Ok(i);
        }
        match r.parse::<usize>() {
            Ok(i) if i < self.headers.len() => Ok(i),
            _ => Err(self.no_such(r)),
        }
    }

    /// Resolves a selection into column indices, in the order given.
    ///
    /// Items are separated by commas; each is a column reference or an
    /// inclusive range `start..end` or `start-end` whose ends are column
    /// references. A reference is first looked up as a header name and
    /// only then read as a 0-based index, so when the header names are
    /// themselves numbers the names win: with the header `2,0,1`, `0` is
    /// the column named "0" (index 1) and `2..1` is indices 0 to 2.
    /// An item that is a header name in full (`x-1`) is that column, not
    /// a range. A range with an empty start or end (`..b`, `3-`), or whose
    /// end comes before its start, is an error; so is a selection with no
    /// items.
    pub fn columns(&self, selection: &ColumnSelection) -> Result<Vec<usize>, DataError> {
        let mut out = Vec::new();
        for item in selection.0.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            if let Ok(i) = self.column(item) {
                out.push(i);
                continue;
            }
            let range = item.split_once("..").or_else(|| item.split_once('-'));
            match range {
                Some((start, end)) => {
                    let (start, end) = (start.trim(), end.trim());
                    if start.is_empty() || end.is_empty() {
                        return Err(DataError::OpenRange {
                            path: self.source.clone(),
                            reference: item.to_string(),
                            no_start: start.is_empty(),
                            no_end: end.is_empty(),
                        });
                    }
                    let (a, b) = (self.column(start)?, self.column(end)?);
                    if a > b {
                        return Err(DataError::ReversedRange {
                            path: self.source.clone(),
                            reference: item.to_string(),
                            start: start.to_string(),
                            start_index: a,
                            end: end.to_string(),
                            end_index: b,
                        });
                    }
                    out.extend(a..=b);
                }
                None => return Err(self.no_such(item)),
            }
        }
        if out.is_empty() {
            // Every item was empty (`""`, `" , "`).
            return Err(DataError::EmptyColumn {
                path: self.source.clone(),
            });
        }
        Ok(out)
    }

    /// The selected columns as numbers, one row per table row. Missing
    /// values (NaN) are empty cells, `?`, and `NA`, `NaN` or `-nan` in any
    /// case; an explicit infinity is an error.
    pub fn numeric(&self, columns: &[usize]) -> Result<Vec<Vec<f64>>, DataError> {
        self.rows
            .iter()
            .zip(&self.lines)
            .map(|(row, &line)| {
                columns
                    .iter()
                    .map(|&c| {
                        let cell = row[c].as_str();
                        if is_missing(cell) {
                            return Ok(f64::NAN);
                        }
                        match cell.parse::<f64>() {
                            Ok(v) if v.is_finite() => Ok(v),
                            // `parse` rounds a too-large magnitude to ±inf.
                            Ok(_) if !spells_inf(cell) => Err(DataError::OutOfRange {
                                path: self.source.clone(),
                                line,
                                column: self.headers[c].clone(),
                                index: c,
                                cell: cell.to_string(),
                            }),
                            _ => Err(DataError::NotNumeric {
                                path: self.source.clone(),
                                line,
                                column: self.headers[c].clone(),
                                index: c,
                                cell: cell.to_string(),
                            }),
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// The text of `column` in every data row, as written (e.g. an id
    /// column carried through to an output file).
    pub fn text(&self, column: usize) -> Vec<String> {
        self.rows
            .iter()
            .map(|r| r.get(column).cloned().unwrap_or_default())
            .collect()
    }

    /// A column of class labels (any text), as indices into the sorted list
    /// of distinct labels, which is returned too.
    pub fn labels(&self, column: usize) -> Result<(Vec<usize>, Vec<String>), DataError> {
        let mut names: Vec<String> = self.rows.iter().map(|r| r[column].clone()).collect();
        if let Some(pos) = names.iter().position(String::is_empty) {
            return Err(DataError::AtLine {
                path: self.source.clone(),
                line: self.lines[pos],
                message: format!("label column `{}` (#{column}) is empty", self.headers[column]),
            });
        }
        names.sort();
        names.dedup();
        let idx = self
            .rows
            .iter()
            .map(|r| names.binary_search(&r[column]).expect("label is in the list"))
            .collect();
        Ok((idx, names))
    }

    /// The header names of the given columns.
    pub fn names(&self, columns: &[usize]) -> Vec<String> {
        columns.iter().map(|&c| self.headers[c].clone()).collect()
    }
}

/// File line numbers of records, from their byte offsets.
///
/// The csv crate's record position is where the reader resumed, i.e. just
/// after the previous record: its line is wrong for a record that follows
/// blank lines (which the reader skips). This finds the record's first
/// byte and counts the line ends before it (`\n`, `\r\n` or a lone `\r`,
/// the terminators the reader accepts).
struct LineIndex<'a> {
    bytes: &'a [u8],
    at: usize,
    line: u64,
}

impl<'a> LineIndex<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        LineIndex { bytes, at: 0, line: 1 }
    }

    /// The 1-based line on which the record at `pos` starts. Records are
    /// asked for in file order, so the scan is linear overall.
    fn line_of(&mut self, pos: &csv::Position) -> u64 {
        let b = self.bytes;
        let mut start = usize::try_from(pos.byte()).map_or(b.len(), |s| s.min(b.len()));
        while start < b.len() && matches!(b[start], b'\r' | b'\n') {
            start += 1;
        }
        if start < self.at {
            (self.at, self.line) = (0, 1);
        }
        for i in self.at..start {
            if b[i] == b'\n' || (b[i] == b'\r' && b.get(i + 1) != Some(&b'\n')) {
                self.line += 1;
            }
        }
        self.at = start;
        self.line
    }
}

/// A CSV parse error as a [`DataError`] naming the file line; `headers`
/// names the columns once the header has been read.
fn csv_error(source: &str, e: csv::Error, headers: Option<&[String]>, index: &mut LineIndex) -> DataError {
    let path = source.to_string();
    match (e.kind(), e.position()) {
        (csv::ErrorKind::Utf8 { err, .. }, Some(pos)) => {
            let i = err.field();
            let message = match headers.and_then(|h| h.get(i)) {
                Some(name) => format!("column `{name}` (#{i}) is not valid UTF-8"),
                None => format!("header cell #{i} is not valid UTF-8"),
            };
            DataError::AtLine {
                path,
                line: index.line_of(pos),
                message,
            }
        }
        (csv::ErrorKind::Io(io), _) => DataError::Io {
            path,
            message: io.to_string(),
        },
        _ => DataError::Malformed {
            path,
            message: e.to_string(),
        },
    }
}

/// Whether a (trimmed) cell is a missing value: empty, `?`, `NA` in any
/// case, or `NaN` in any case with an optional sign (`nan`, `NAN`, `-nan`,
/// as other tools write it).
fn is_missing(cell: &str) -> bool {
    let unsigned = cell.strip_prefix(['+', '-']).unwrap_or(cell);
    cell.is_empty() || cell == "?" || cell.eq_ignore_ascii_case("na") || unsigned.eq_ignore_ascii_case("nan")
}

/// Whether a cell spells infinity explicitly (`inf`, `-Infinity`, `+INF`),
/// rather than being a finite-looking number too large for f64.
fn spells_inf(cell: &str) -> bool {
    let t = cell.strip_prefix(['+', '-']).unwrap_or(cell).to_ascii_lowercase();
    matches!(t.as_str(), "inf" | "infinity")
}

/// Which ends an open column range lacks, for its error message.
fn missing_ends(no_start: bool, no_end: bool) -> &'static str {
    match (no_start, no_end) {
        (true, true) => "start or end",
        (true, false) => "start",
        _ => "end",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(s: &str) -> Result<Table, DataError> {
        Table::from_reader(s.as_bytes(), "test.csv")
    }

    #[test]
    fn selects_by_name_index_and_range() {
        let tb = t("a,b,c,d\n1,2,3,x\n4,5,6,y\n").unwrap();
        assert_eq!(tb.columns(&ColumnSelection("a,2".into())).unwrap(), vec![0, 2]);
        assert_eq!(tb.columns(&ColumnSelection("b..d".into())).unwrap(), vec![1, 2, 3]);
        assert_eq!(tb.columns(&ColumnSelection("0-1".into())).unwrap(), vec![0, 1]);
        assert_eq!(tb.numeric(&[0, 2]).unwrap(), vec![vec![1.0, 3.0], vec![4.0, 6.0]]);
        let (l, names) = tb.labels(3).unwrap();
        assert_eq!((l, names), (vec![0, 1], vec!["x".to_string(), "y".to_string()]));
    }

    #[test]
    fn ragged_rows_name_the_line() {
        let e = t("a,b\n1,2\n3\n").unwrap_err().to_string();
        assert!(e.contains("test.csv:3"), "{e}");
    }

    #[test]
    fn non_numeric_cells_name_line_and_column() {
        let tb = t("a,b\n1,2\n3,oops\n").unwrap();
        let e = tb.numeric(&[0, 1]).unwrap_err().to_string();
        assert!(
            e.contains("test.csv:3") && e.contains("`b`") && e.contains("oops"),
            "{e}"
        );
    }

    #[test]
    fn missing_cells_are_nan() {
        let tb = t("a,b\n1,\nNA,2\n").unwrap();
        let v = tb.numeric(&[0, 1]).unwrap();
        assert!(v[0][1].is_nan() && v[1][0].is_nan());
        // NaN and NA in any case, NaN with a sign, `?` and blank cells
        // (cells are trimmed).
        for cell in [
            "", " ", "?", " ? ", "NA", "na", "Na", "nA", "NaN", "nan", "NAN", "nAn", "-nan", "+nan", "-NaN", "+NAN",
        ] {
            let tb = t(&format!("a,b\n{cell},1\n")).unwrap();
            let v = tb.numeric(&[0, 1]).unwrap();
            assert!(v[0][0].is_nan() && v[0][1] == 1.0, "{cell:?}: {v:?}");
        }
        // Near misses are not missing values but unreadable cells.
        for cell in ["-na", "+NA", "n/a", "nana", "--nan", "??", "-", "none", "null"] {
            let tb = t(&format!("a\n{cell}\n")).unwrap();
            let e = tb.numeric(&[0]).unwrap_err();
            assert!(matches!(e, DataError::NotNumeric { line: 2, .. }), "{cell}: {e:?}");
        }
    }

    #[test]
    fn unknown_columns_list_the_header() {
        let tb = t("alpha,beta\n1,2\n").unwrap();
        let e = tb.columns(&ColumnSelection("gamma".into())).unwrap_err().to_string();
        assert!(e.contains("gamma") && e.contains("alpha, beta"), "{e}");
        assert!(tb.column("7").is_err());
    }

    #[test]
    fn repeated_header_names_are_errors_naming_both_columns() {
        let e = t("a,a,b\n1,2,3\n").unwrap_err();
        assert!(matches!(e, DataError::AtLine { line: 1, .. }), "{e:?}");
        let e = e.to_string();
        assert!(
            e.starts_with("test.csv:1:") && e.contains("`a`") && e.contains("#0") && e.contains("#1"),
            "{e}"
        );
        // Trimmed names are compared; the first repeat is reported.
        let e = t("x, y ,z,y,x\n1,2,3,4,5\n").unwrap_err().to_string();
        assert!(e.contains("`y`") && e.contains("#1") && e.contains("#3"), "{e}");
        // Unnamed columns cannot be selected by name and may repeat.
        assert!(t("a,,\n1,2,3\n").is_ok());
    }

    #[test]
    fn reversed_ranges_name_both_ends() {
        let tb = t("O1a,O2a,O9a,k\n1,2,3,4\n").unwrap();
        let e = tb.columns(&ColumnSelection("O9a..O1a".into())).unwrap_err();
        assert!(
            matches!(
                &e,
                DataError::ReversedRange {
                    start_index: 2,
                    end_index: 0,
                    ..
                }
            ),
            "{e:?}"
        );
        let e = e.to_string();
        assert!(
            e.contains("test.csv") && e.contains("`O9a`") && e.contains("`O1a`") && e.contains("before its start"),
            "{e}"
        );
        assert!(!e.contains("no column"), "{e}");
        let e = tb.columns(&ColumnSelection("k, 3-1".into())).unwrap_err().to_string();
        assert!(
            e.contains("`3-1`") && e.contains("end `1` (#1)") && e.contains("start `3` (#3)"),
            "{e}"
        );
        // A one-column range is fine; an unknown end is still "no column".
        assert_eq!(tb.columns(&ColumnSelection("O2a..O2a".into())).unwrap(), vec![1]);
        let e = tb.columns(&ColumnSelection("O1a..O7a".into())).unwrap_err().to_string();
        assert!(e.contains("no column `O7a`"), "{e}");
    }

    #[test]
    fn header_names_win_over_indices() {
        let tb = t("2,0,1\n10,20,30\n").unwrap();
        let sel = |s: &str| tb.columns(&ColumnSelection(s.into())).unwrap();
        assert_eq!(tb.column("0").unwrap(), 1);
        assert_eq!(sel("0"), vec![1]);
        assert_eq!(sel("2,1"), vec![0, 2]);
        assert_eq!(sel("2..1"), vec![0, 1, 2]);
        assert_eq!(sel("0-1"), vec![1, 2]);
        // A header name containing `-` is that column, not a range.
        let tb = t("x-1,x-2\n1,2\n").unwrap();
        assert_eq!(tb.columns(&ColumnSelection("x-2".into())).unwrap(), vec![1]);
        assert_eq!(tb.columns(&ColumnSelection("x-1..x-2".into())).unwrap(), vec![0, 1]);
    }

    #[test]
    fn empty_references_and_open_ranges_are_errors() {
        // Unnamed columns 1 and 3: an empty reference must not match them.
        let tb = t("a,,b,,y,k\n1,2,3,4,5,6\n").unwrap();
        let sel = |s: &str| tb.columns(&ColumnSelection(s.into()));
        for (item, missing) in [
            ("..b", "start"),
            ("a..", "end"),
            ("-3", "start"),
            ("3-", "end"),
            ("..", "start or end"),
            ("-", "start or end"),
            (" .. b", "start"),
            ("a ..", "end"),
        ] {
            let e = sel(&format!("k, {item}")).unwrap_err();
            assert!(
                matches!(&e, DataError::OpenRange { reference, .. } if reference == item.trim()),
                "{item}: {e:?}"
            );
            let e = e.to_string();
            let want = format!("test.csv: column range `{}` has no {missing};", item.trim());
            assert!(e.starts_with(&want), "{item}: {e}");
        }
        for r in ["", "  "] {
            let e = tb.column(r).unwrap_err();
            assert!(matches!(e, DataError::EmptyColumn { .. }), "{r:?}: {e:?}");
            assert!(e.to_string().starts_with("test.csv: empty column reference"), "{e}");
        }
        // A selection of nothing but separators selects nothing.
        for s in ["", " , ,"] {
            let e = sel(s).unwrap_err();
            assert!(matches!(e, DataError::EmptyColumn { .. }), "{s:?}: {e:?}");
        }
        // Empty items between commas are still skipped, and unnamed
        // columns are selected by index.
        assert_eq!(sel("a,,b,").unwrap(), vec![0, 2]);
        assert_eq!(sel("1,3").unwrap(), vec![1, 3]);
        assert_eq!(sel("a..b").unwrap(), vec![0, 1, 2]);
        assert_eq!(sel("1-3").unwrap(), vec![1, 2, 3]);
        // Names that start or end with `-` or `..` are still selectable in
        // full, and as range ends split at `..`.
        let tb = t("-3,3-,..b,a..,z\n1,2,3,4,5\n").unwrap();
        let sel = |s: &str| tb.columns(&ColumnSelection(s.into()));
        assert_eq!(sel("-3,3-,..b,a..").unwrap(), vec![0, 1, 2, 3]);
        assert_eq!(sel("-3..a..").unwrap(), vec![0, 1, 2, 3]);
        assert_eq!(sel("3-..z").unwrap(), vec![1, 2, 3, 4]);
        let e = sel("z-").unwrap_err();
        assert!(matches!(e, DataError::OpenRange { no_end: true, .. }), "{e:?}");
    }

    #[test]
    fn numbers_beyond_f64_are_out_of_range_not_unreadable() {
        let tb = t("a,b\n1,2\n3,1e400\n-1e999,4\n").unwrap();
        let e = tb.numeric(&[0, 1]).unwrap_err();
        assert!(matches!(e, DataError::OutOfRange { line: 3, index: 1, .. }), "{e:?}");
        let e = e.to_string();
        assert!(
            e.starts_with("test.csv:3:") && e.contains("`b` (#1)") && e.contains("`1e400`"),
            "{e}"
        );
        assert!(
            e.contains("out of range for a 64-bit float") && !e.contains("cannot read"),
            "{e}"
        );
        let e = tb.numeric(&[0]).unwrap_err().to_string();
        assert!(
            e.starts_with("test.csv:4:") && e.contains("`-1e999`") && e.contains("out of range"),
            "{e}"
        );
        // Explicit infinities stay unreadable (NaN in any spelling is a
        // missing value); a tiny magnitude underflows to zero, which is a
        // number.
        for cell in ["inf", "-Infinity", "+INF", "infinity", "-inf"] {
            let tb = t(&format!("a\n{cell}\n")).unwrap();
            let e = tb.numeric(&[0]).unwrap_err();
            assert!(matches!(e, DataError::NotNumeric { line: 2, .. }), "{cell}: {e:?}");
        }
        assert_eq!(t("a\n1e-400\n").unwrap().numeric(&[0]).unwrap(), vec![vec![0.0]]);
    }

    #[test]
    fn errors_use_file_lines_past_blank_lines_and_quoted_newlines() {
        // Line 1 header, 2 blank, 3 data, 4-5 one quoted record, 6 blank, 7 bad.
        let text = "a,b,c\n\n1,2,x\n3,\"multi\nline\",y\n\n5,oops,z\n8,9\n";
        let tb = t(&text[..text.rfind("8,9").unwrap()]).unwrap();
        assert_eq!(tb.lines(), &[3, 4, 7]);
        let e = tb.numeric(&[0, 1]).unwrap_err().to_string();
        assert!(e.starts_with("test.csv:4:"), "{e}");
        assert_eq!(tb.numeric(&[0]).unwrap().len(), 3); // column a is numeric throughout
        let e = t(text).unwrap_err().to_string();
        assert!(e.starts_with("test.csv:8:"), "{e}");
        // CRLF and lone-CR line ends count the same; a whitespace-only
        // line is blank too.
        let e = t("a,b\r\n1,2\r\n\r\n3\r\n").unwrap_err().to_string();
        assert!(e.starts_with("test.csv:4:"), "{e}");
        let e = t("a,b\r1,2\r\r3\r").unwrap_err().to_string();
        assert!(e.starts_with("test.csv:4:"), "{e}");
        assert_eq!(t("a,b\n  \n1,2\n").unwrap().lines(), &[3]);
        // Blank lines before the header move it down too.
        let e = t("\n\na,a\n1,2\n").unwrap_err().to_string();
        assert!(e.starts_with("test.csv:3:"), "{e}");
        // An empty label names its file line and column.
        let tb = t("f,k\n1,x\n\n2,\n").unwrap();
        let e = tb.labels(1).unwrap_err().to_string();
        assert!(e.starts_with("test.csv:4:") && e.contains("`k` (#1)"), "{e}");
    }

    #[test]
    fn invalid_utf8_names_the_file_line() {
        let r = |b: &[u8]| Table::from_reader(b, "test.csv").unwrap_err().to_string();
        let e = r(b"a,b\n1,2\n3,\xff\n");
        assert!(
            e.starts_with("test.csv:3:") && e.contains("`b` (#1)") && e.contains("UTF-8"),
            "{e}"
        );
        assert!(!e.contains("record"), "{e}");
        let e = r(b"a,\xff\n1,2\n");
        assert!(
            e.starts_with("test.csv:1:") && e.contains("#1") && e.contains("UTF-8"),
            "{e}"
        );
    }

    #[test]
    fn empty_files_are_errors() {
        assert!(t("").is_err());
        assert!(t("a,b\n").is_err());
    }

    #[test]
    fn a_file_with_another_separator_gets_a_hint() {
        for text in ["a;b;kind\n1;2;x\n", "a;b;kind\n1,5;2,3;x\n"] {
            let e = Table::from_reader(text.as_bytes(), "semi.csv").unwrap_err().to_string();
            assert!(e.starts_with("semi.csv:1: ") && e.contains("separated by ';'"), "{e}");
        }
        let e = Table::from_reader("a\tb\n1\t2\n".as_bytes(), "tab.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("separated by '\\t'"), "{e}");
        let t = Table::from_reader("a,b\n1,2\n".as_bytes(), "comma.csv").unwrap();
        assert!(!t.column("c").unwrap_err().to_string().contains("separated by"));
    }
}
