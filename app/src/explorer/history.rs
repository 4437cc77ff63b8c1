//! The history the plots draw: every row the session recorded, by column.

/// History rows of the current run.
#[derive(Clone, Debug, Default)]
pub struct History {
    /// Column names (as in `history.csv`).
    pub header: Vec<String>,
    /// Rows in time order.
    pub rows: Vec<Vec<f64>>,
    /// The unit system of the values.
    pub units: solver::units::UnitSystem,
    /// The parent run's rows after the latest branch point (drawn faded).
    pub parent: Vec<Vec<f64>>,
}

impl History {
    /// Forgets the rows and takes a new header and unit system (a restart).
    pub fn reset(&mut self, header: &[String], units: solver::units::UnitSystem) {
        self.header = header.to_vec();
        self.units = units;
        self.rows.clear();
        self.parent.clear();
    }

    /// A branch starts at simulated time `t` (s): the rows after it become the
    /// parent's, and the branch's rows follow from `t` on.
    pub fn branch_at(&mut self, t: f64) {
        let keep = self.rows.partition_point(|r| r[0] <= t);
        self.parent = self.rows.split_off(keep);
    }

    /// `[time in ms, column * scale]` points of the parent's column `name`.
    pub fn parent_series(&self, name: &str, scale: f64) -> Vec<[f64; 2]> {
        let ms = self.units.table().time.si * 1e3;
        match self.column(name) {
            Some(c) => self.parent.iter().map(|r| [r[0] * ms, r[c] * scale]).collect(),
            None => Vec::new(),
        }
    }

    /// Appends rows, skipping any not later than the last (a re-sent row).
    pub fn extend(&mut self, rows: impl IntoIterator<Item = Vec<f64>>) {
        for r in rows {
            let last = self.rows.last().map(|l| l[0]);
            if last.is_none_or(|t| r[0] > t) {
                self.rows.push(r);
            }
        }
    }

    /// Index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// `[time in ms, column * scale]` points of column `name`.
    pub fn series(&self, name: &str, scale: f64) -> Vec<[f64; 2]> {
        let ms = self.units.table().time.si * 1e3;
        match self.column(name) {
            Some(c) => self.rows.iter().map(|r| [r[0] * ms, r[c] * scale]).collect(),
            None => Vec::new(),
        }
    }

    /// The rows as CSV text (header line, then one line per row, full precision).
    pub fn to_csv(&self) -> String {
        let mut s = solver::io::units_comment(self.units);
        s.push_str(&self.header.join(","));
        s.push('\n');
        for r in &self.rows {
            let line: Vec<String> = r.iter().map(|v| format!("{v:e}")).collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_keep_time_order_and_series_scale_to_milliseconds() {
        let mut h = History::default();
        h.reset(&["time".into(), "f".into()], solver::units::UnitSystem::Si);
        h.extend([vec![0.0, 1.0], vec![1e-3, 2.0], vec![1e-3, 9.0], vec![2e-3, 3.0]]);
        assert_eq!(h.series("f", 0.5), vec![[0.0, 0.5], [1.0, 1.0], [2.0, 1.5]]);
        assert!(h.series("missing", 1.0).is_empty());
        let units =
            "# units: SI (length m, time s, mass kg, force N, stress Pa, energy J, velocity m/s, density kg/m^3)\n";
        assert_eq!(h.to_csv(), format!("{units}time,f\n0e0,1e0\n1e-3,2e0\n2e-3,3e0\n"));
    }
}
