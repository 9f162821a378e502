//! Tables (the plotted numbers) and CSV output (written atomically by [`bubbly::geom`]).

use bubbly::geom::write_atomic;
use std::path::{Path, PathBuf};

pub type R<T> = Result<T, Box<dyn std::error::Error + Send + Sync>>;

/// One CSV field: a finite number, a label, or empty (e.g. an infeasible landscape point).
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    Num(f64),
    Str(String),
    Empty,
}

impl From<f64> for Cell {
    fn from(x: f64) -> Self {
        Cell::Num(x)
    }
}
impl From<Option<f64>> for Cell {
    fn from(x: Option<f64>) -> Self {
        x.map_or(Cell::Empty, Cell::Num)
    }
}
impl From<&str> for Cell {
    fn from(s: &str) -> Self {
        Cell::Str(s.to_string())
    }
}
impl From<String> for Cell {
    fn from(s: String) -> Self {
        Cell::Str(s)
    }
}
impl From<bool> for Cell {
    fn from(b: bool) -> Self {
        Cell::Num(if b { 1.0 } else { 0.0 })
    }
}
impl From<u32> for Cell {
    fn from(x: u32) -> Self {
        Cell::Num(x as f64)
    }
}

/// A table written to `data/<file>.csv` before anything is drawn from it.
#[derive(Debug, Clone)]
pub struct Table {
    pub file: String,
    pub columns: Vec<&'static str>,
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    pub fn new(file: impl Into<String>, columns: &[&'static str]) -> Self {
        Self {
            file: file.into(),
            columns: columns.to_vec(),
            rows: Vec::new(),
        }
    }

    pub fn push(&mut self, row: Vec<Cell>) {
        assert_eq!(row.len(), self.columns.len(), "row width of {}", self.file);
        self.rows.push(row);
    }

    fn index(&self, col: &str) -> usize {
        self.columns
            .iter()
            .position(|c| *c == col)
            .unwrap_or_else(|| panic!("{}: no column {col}", self.file))
    }

    /// Rows whose string column `col` equals `value`.
    pub fn filter(&self, col: &str, value: &str) -> Table {
        let i = self.index(col);
        let rows = self
            .rows
            .iter()
            .filter(|r| matches!(&r[i], Cell::Str(s) if s == value))
            .cloned()
            .collect();
        Table {
            file: self.file.clone(),
            columns: self.columns.clone(),
            rows,
        }
    }

    /// Numeric column (None for empty fields).
    pub fn opt(&self, col: &str) -> Vec<Option<f64>> {
        let i = self.index(col);
        self.rows
            .iter()
            .map(|r| match &r[i] {
                Cell::Num(x) => Some(*x),
                _ => None,
            })
            .collect()
    }

    /// Numeric column, empty fields skipped.
    pub fn f(&self, col: &str) -> Vec<f64> {
        self.opt(col).into_iter().flatten().collect()
    }

    /// Pairs (x, y) of two numeric columns, rows with an empty field skipped.
    pub fn xy(&self, x: &str, y: &str) -> Vec<(f64, f64)> {
        self.opt(x)
            .into_iter()
            .zip(self.opt(y))
            .filter_map(|(a, b)| Some((a?, b?)))
            .collect()
    }

    /// Distinct values of a string column, in order of appearance.
    pub fn distinct(&self, col: &str) -> Vec<String> {
        let i = self.index(col);
        let mut out: Vec<String> = Vec::new();
        for r in &self.rows {
            if let Cell::Str(s) = &r[i]
                && !out.contains(s)
            {
                out.push(s.clone());
            }
        }
        out
    }

    /// CSV text: header row, then rows; numbers in shortest round-trip form. Refuses NaN/inf.
    pub fn to_csv(&self) -> R<String> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&self.columns)?;
        for row in &self.rows {
            let mut rec = Vec::with_capacity(row.len());
            for (j, c) in row.iter().enumerate() {
                rec.push(match c {
                    Cell::Num(x) if x.is_finite() => format!("{x}"),
                    Cell::Num(x) => {
                        return Err(format!(
                            "{}: non-finite value {x} in column {}",
                            self.file, self.columns[j]
                        )
                        .into());
                    }
                    Cell::Str(s) => s.clone(),
                    Cell::Empty => String::new(),
                });
            }
            w.write_record(&rec)?;
        }
        Ok(String::from_utf8(w.into_inner()?)?)
    }

    /// Write `dir/<file>.csv` atomically; returns the path.
    pub fn write(&self, dir: &Path) -> R<PathBuf> {
        let path = dir.join(format!("{}.csv", self.file));
        write_atomic(&path, self.to_csv()?.as_bytes())?;
        Ok(path)
    }
}

/// Read a CSV someone else wrote (benchmark, VM shells): header → rows of strings.
pub fn read_csv(path: &Path) -> R<(Vec<String>, Vec<Vec<String>>)> {
    let mut r = csv::ReaderBuilder::new()
        .flexible(true)
        .trim(csv::Trim::All)
        .from_path(path)?;
    let header = r.headers()?.iter().map(str::to_string).collect();
    let mut rows = Vec::new();
    for rec in r.records() {
        rows.push(rec?.iter().map(str::to_string).collect());
    }
    Ok((header, rows))
}
