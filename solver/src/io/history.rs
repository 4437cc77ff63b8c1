//! `history.csv`: one row per output frame. Rows go to `history.csv.tmp`, which is
//! renamed to `history.csv` when the writer finishes or is dropped, so a run that
//! stops early still leaves a complete file of what it logged.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The first line of a history CSV: `# units: SI (length m, time s, ...)`.
/// Readers skip lines that start with `#` (pandas: `comment="#"`).
pub fn units_comment(units: crate::units::UnitSystem) -> String {
    format!("# units: {}\n", units.describe())
}

/// Writes the history table.
pub struct HistoryWriter {
    out: Option<BufWriter<File>>,
    tmp: PathBuf,
    path: PathBuf,
    columns: usize,
}

impl HistoryWriter {
    /// Creates the file and writes the units comment and the header.
    pub fn create(path: &Path, header: &[String], units: crate::units::UnitSystem) -> std::io::Result<Self> {
        let tmp = path.with_extension("csv.tmp");
        let mut out = BufWriter::new(File::create(&tmp)?);
        write!(out, "{}", units_comment(units))?;
        writeln!(out, "{}", header.join(","))?;
        Ok(HistoryWriter { out: Some(out), tmp, path: path.to_path_buf(), columns: header.len() })
    }

    /// Appends a row (as many values as header columns), full precision.
    pub fn row(&mut self, values: &[f64]) -> std::io::Result<()> {
        debug_assert_eq!(values.len(), self.columns);
        if let Some(out) = &mut self.out {
            let mut first = true;
            for v in values {
                if !first {
                    out.write_all(b",")?;
                }
                first = false;
                write!(out, "{v:e}")?;
            }
            out.write_all(b"\n")?;
        }
        Ok(())
    }

    /// Flushes and moves the file into place.
    pub fn finish(&mut self) -> std::io::Result<()> {
        if let Some(mut out) = self.out.take() {
            out.flush()?;
            drop(out);
            std::fs::rename(&self.tmp, &self.path)?;
        }
        Ok(())
    }
}

impl Drop for HistoryWriter {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}
