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
/// and inclusive index ranges (`a..b` or `a-b`); a name that matches a
/// header wins over reading it as an index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnSelection(pub String);

impl Table {
    /// Reads a CSV file whose first row is the header.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, DataError> {
        let path = path.as_ref();
        let f = std::fs::File::open(path).map_err(|e| DataError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_reader(f, path.display().to_string())
    }

    /// Reads CSV text from any reader; `source` names it in errors.
    pub fn from_reader<R: std::io::Read>(reader: R, source: impl Into<String>) -> Result<Self, DataError> {
        let source = source.into();
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(reader);
        let headers: Vec<String> = rdr
            .headers()
            .map_err(|e| DataError::Malformed {
                path: source.clone(),
                message: e.to_string(),
            })?
            .iter()
            .map(str::to_string)
            .collect();
        if headers.is_empty() || headers.iter().all(String::is_empty) {
            return Err(DataError::Malformed {
                path: source,
                message: "no header row".into(),
            });
        }
        let mut rows = Vec::new();
        let mut lines = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(|e| DataError::Malformed {
                path: source.clone(),
                message: e.to_string(),
            })?;
            let line = rec.position().map_or(0, |p| p.line());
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

    /// Resolves one column reference (a name, or a 0-based index).
    pub fn column(&self, reference: &str) -> Result<usize, DataError> {
        let r = reference.trim();
        if let Some(i) = self.headers.iter().position(|h| h == r) {
            return Ok(i);
        }
        match r.parse::<usize>() {
            Ok(i) if i < self.headers.len() => Ok(i),
            _ => Err(self.no_such(r)),
        }
    }

    /// Resolves a selection into column indices, in the order given.
    pub fn columns(&self, selection: &ColumnSelection) -> Result<Vec<usize>, DataError> {
        let mut out = Vec::new();
        for item in selection.0.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            if let Ok(i) = self.column(item) {
                out.push(i);
                continue;
            }
            let range = item.split_once("..").or_else(|| item.split_once('-'));
            match range {
                Some((a, b)) => {
                    let (a, b) = (self.column(a)?, self.column(b)?);
                    if a > b {
                        return Err(self.no_such(item));
                    }
                    out.extend(a..=b);
                }
                None => return Err(self.no_such(item)),
            }
        }
        if out.is_empty() {
            return Err(self.no_such(&selection.0));
        }
        Ok(out)
    }

    /// The selected columns as numbers, one row per table row. Empty
    /// cells and `NaN`, `NA`, `?` are missing values (NaN).
    pub fn numeric(&self, columns: &[usize]) -> Result<Vec<Vec<f64>>, DataError> {
        self.rows
            .iter()
            .zip(&self.lines)
            .map(|(row, &line)| {
                columns
                    .iter()
                    .map(|&c| {
                        let cell = row[c].as_str();
                        if cell.is_empty() || matches!(cell, "NaN" | "nan" | "NA" | "?") {
                            return Ok(f64::NAN);
                        }
                        match cell.parse::<f64>() {
                            Ok(v) if v.is_finite() => Ok(v),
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

    /// A column of class labels (any text), as indices into the sorted list
    /// of distinct labels, which is returned too.
    pub fn labels(&self, column: usize) -> Result<(Vec<usize>, Vec<String>), DataError> {
        let mut names: Vec<String> = self.rows.iter().map(|r| r[column].clone()).collect();
        if let Some(pos) = names.iter().position(String::is_empty) {
            return Err(DataError::Malformed {
                path: self.source.clone(),
                message: format!(
                    "line {}: label column `{}` is empty",
                    self.lines[pos], self.headers[column]
                ),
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
    }

    #[test]
    fn unknown_columns_list_the_header() {
        let tb = t("alpha,beta\n1,2\n").unwrap();
        let e = tb.columns(&ColumnSelection("gamma".into())).unwrap_err().to_string();
        assert!(e.contains("gamma") && e.contains("alpha, beta"), "{e}");
        assert!(tb.column("7").is_err());
    }

    #[test]
    fn empty_files_are_errors() {
        assert!(t("").is_err());
        assert!(t("a,b\n").is_err());
    }
}
