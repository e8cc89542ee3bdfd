//! Body-region limits for an energy-tank controller, computed from a table the user supplies.
//!
//! The table gives, per body region, the effective spring constant `k` (N/m) of the body at
//! that region, the region's effective mass `m_H` (kg) and the largest force `F` (N) the region
//! may feel. The model is the energy-transfer one of ISO/TS 15066, Annex A, written here as
//! formulas only (no number of the standard is in phs): the body region is a linear spring of
//! stiffness `k` behind a mass `m_H`, struck by a robot of effective mass `m_R`.
//!
//! * **Energy limit** `E = F² / (2k)` (J). A linear spring pressed by `δ` stores `½ k δ²` and
//!   pushes back with `k δ`; at the force `F` it holds `½ k (F/k)² = F²/(2k)`. So if at most `E`
//!   can flow into the body spring, its force stays at most `√(2 k E) = F`. That is what the
//!   tank's `E_max` bounds: the energy-tank controller keeps `E_tot` (the energy of its virtual
//!   spring and of the moving plant, all the energy it can release into a contact at once) at
//!   most `E_max`, so a tank whose `E_tot ≤ E` can never press a body spring of stiffness `k`
//!   harder than `F`. Set `E_max = E` of the most sensitive region the robot may touch.
//! * **Reduced mass** `μ = (1/m_H + 1/m_R)⁻¹` (kg): in a collision of the robot (`m_R`, speed
//!   `v`) with the body region (`m_H`, at rest), the energy of their relative motion, the part
//!   a contact spring between them can take up, is `½ μ v²`.
//! * **Speed limit** `v_max = F / √(μ k)` (m/s): the speed whose transfer `½ μ v² = F²/(2k)`
//!   fills the body spring up to the force `F`, for a robot that brings only its kinetic
//!   energy into the contact.
//!
//! Both limits assume what Annex A assumes: a linear body spring, energy passed to it without
//! loss, and no energy added during the contact (the tank's power limit bounds that).
//!
//! The numbers are the user's: a table must say where they come from in a comment line
//! ([`RegionTable::read`] refuses one that does not). `examples/safety/body_regions.csv` holds
//! illustrative round values for the examples, not values for any certification.
//!
//! The table is CSV text:
//!
//! ```text
//! # source: where these numbers come from (required)
//! region,k,m_H,F
//! hand,60000,1,200
//! ```
//!
//! Lines starting with `#` are comments, blank lines are skipped, the header names the columns
//! `region`, `k`, `m_H` and `F` once each in any order (case-sensitive), then one row per
//! region. Every error names the file, the line and the column (1-based, in characters) of the
//! field at fault.
//!
//! ```
//! use phs_cli::limits::{RegionTable, RobotMass, limits};
//!
//! let table = RegionTable::read("# illustrative\nregion,k,m_H,F\nhand,60000,1,200\n", "t.csv")?;
//! let hand = &limits(&table, RobotMass::new(4.0)?)[0];
//! assert!((hand.energy - 1.0 / 3.0).abs() < 1e-15); // 200² / (2 · 60000) J
//! assert!((hand.reduced_mass - 0.8).abs() < 1e-15); // 1 / (1/1 + 1/4) kg
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::HashMap;
use std::fmt;
use std::path::Path;

use phs_model::did_you_mean;

use crate::csv::{fields, shown};

/// The largest table file read, in bytes (1 MiB: some ten thousand regions).
pub const MAX_TABLE_BYTES: u64 = 1024 * 1024;

/// The smallest number a table (or the robot's mass) may hold, in SI units.
///
/// With every input in `[MIN_VALUE, MAX_VALUE]`, `F²`, `1/m`, `μ k` and their quotients stay
/// normal finite numbers, so every limit computed is finite and positive.
pub const MIN_VALUE: f64 = 1e-100;
/// The largest number a table (or the robot's mass) may hold, in SI units (see [`MIN_VALUE`]).
pub const MAX_VALUE: f64 = 1e100;

/// A column of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Column {
    Region,
    Stiffness,
    HumanMass,
    Force,
}

impl Column {
    const ALL: [Column; 4] = [Column::Region, Column::Stiffness, Column::HumanMass, Column::Force];

    /// The name in the header.
    fn name(self) -> &'static str {
        match self {
            Column::Region => "region",
            Column::Stiffness => "k",
            Column::HumanMass => "m_H",
            Column::Force => "F",
        }
    }

    fn unit(self) -> &'static str {
        match self {
            Column::Region => "",
            Column::Stiffness => "N/m",
            Column::HumanMass => "kg",
            Column::Force => "N",
        }
    }
}

/// One body region of a table.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// Its name, as the table writes it.
    pub name: String,
    /// The effective spring constant `k` of the body at this region (N/m).
    pub stiffness: f64,
    /// The region's effective mass `m_H` (kg).
    pub human_mass: f64,
    /// The largest force `F` the region may feel (N).
    pub force: f64,
    /// The table's line (1-based) that gives it.
    pub line: usize,
}

/// A table of body regions, read and checked (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct RegionTable {
    path: String,
    provenance: Vec<String>,
    regions: Vec<Region>,
}

/// An error of a table: the file, where in it (line and column, 1-based), and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub struct TableError {
    /// The file, as given.
    pub path: String,
    /// The line and column (1-based, in characters) of the field at fault; `None` for a file
    /// that could not be read at all (a directory, a missing file).
    pub at: Option<(usize, usize)>,
    /// What is wrong, and what to write instead.
    pub message: String,
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.at {
            Some((line, column)) => write!(f, "{}:{line}:{column}: {}", self.path, self.message),
            None => write!(f, "{}: {}", self.path, self.message),
        }
    }
}

impl std::error::Error for TableError {}

/// A comment line's text (after the `#`, trimmed; possibly empty).
fn comment(line: &str) -> Option<&str> {
    line.trim_start().strip_prefix('#').map(str::trim)
}

/// The header: which column each field of a row is.
struct Header {
    columns: Vec<Column>,
}

impl Header {
    fn read(fields: &[(usize, &str)], line: usize) -> Result<Self, (usize, usize, String)> {
        let mut columns: Vec<(usize, Column)> = Vec::new();
        for &(at, name) in fields {
            let Some(c) = Column::ALL.into_iter().find(|c| c.name() == name) else {
                let hint = did_you_mean(name, Column::ALL.iter().map(|c| c.name()));
                let what = if name.is_empty() {
                    "an empty column name".to_owned()
                } else {
                    format!("unknown column '{}'", shown(name))
                };
                return Err((
                    line,
                    at,
                    format!("{what}{hint}; the header names the columns region, k, m_H and F, in any order"),
                ));
            };
            if let Some((first, _)) = columns.iter().find(|(_, d)| *d == c) {
                return Err((line, at, format!("column '{}' appears twice (first at column {first})", c.name())));
            }
            columns.push((at, c));
        }
        let missing: Vec<&str> =
            Column::ALL.iter().filter(|c| !columns.iter().any(|(_, d)| d == *c)).map(|c| c.name()).collect();
        if !missing.is_empty() {
            return Err((
                line,
                1,
                format!(
                    "the header lacks the column{} {}; it must name region, k, m_H and F, in any order",
                    if missing.len() > 1 { "s" } else { "" },
                    missing.join(", ")
                ),
            ));
        }
        Ok(Header { columns: columns.into_iter().map(|(_, c)| c).collect() })
    }

    /// A row of the table at `line` (its text `text`), given the lines of the regions read
    /// before it, by name.
    fn row(
        &self,
        fields: &[(usize, &str)],
        line: usize,
        text: &str,
        seen: &HashMap<String, usize>,
    ) -> Result<Region, (usize, usize, String)> {
        let want = self.columns.len();
        if fields.len() != want {
            let names: Vec<&str> = self.columns.iter().map(|c| c.name()).collect();
            let (at, what) = match fields.get(want) {
                Some(&(at, _)) => (at, "more"),
                None => (text.chars().count() + 1, "fewer"),
            };
            return Err((
                line,
                at,
                format!("this row has {} fields, {what} than the header's {want} ({})", fields.len(), names.join(",")),
            ));
        }
        let mut region = Region { name: String::new(), stiffness: 0.0, human_mass: 0.0, force: 0.0, line };
        for (&c, &(at, field)) in self.columns.iter().zip(fields) {
            let fail = |message: String| (line, at, message);
            match c {
                Column::Region => {
                    if field.is_empty() {
                        return Err(fail("a region needs a name".to_owned()));
                    }
                    if field.starts_with('"') {
                        return Err(fail(
                            "quoted fields are not read: write the name without quotes or commas".to_owned(),
                        ));
                    }
                    if field.chars().any(char::is_control) {
                        return Err(fail(format!("the region name '{}' holds a control character", shown(field))));
                    }
                    if let Some(first) = seen.get(field) {
                        return Err(fail(format!("region '{}' is already on line {first}", shown(field))));
                    }
                    field.clone_into(&mut region.name);
                }
                Column::Stiffness => region.stiffness = number(field, c).map_err(fail)?,
                Column::HumanMass => region.human_mass = number(field, c).map_err(fail)?,
                Column::Force => region.force = number(field, c).map_err(fail)?,
            }
        }
        Ok(region)
    }
}

/// A number of column `c`: finite, > 0 and within [`MIN_VALUE`, `MAX_VALUE`].
fn number(text: &str, c: Column) -> Result<f64, String> {
    let bad = |why: &str| format!("{} must be a finite number > 0, not '{}'{why}", c.name(), shown(text));
    let Ok(v) = text.parse::<f64>() else {
        let hint = text
            .chars()
            .find_map(|ch| phs_elements::expression::ascii_lookalike(ch).map(|a| (ch, a)))
            .map_or(String::new(), |(ch, a)| format!(" ('{ch}' (U+{:04X}) is not '{a}')", ch as u32));
        return Err(bad(&hint));
    };
    if v.is_infinite() && text.bytes().any(|b| b.is_ascii_digit()) {
        return Err(bad(" (beyond the largest 64-bit float)"));
    }
    if !v.is_finite() || v <= 0.0 {
        return Err(bad(""));
    }
    if !(MIN_VALUE..=MAX_VALUE).contains(&v) {
        return Err(format!(
            "{} = {} {} is outside the range a table may hold, {MIN_VALUE:e} to {MAX_VALUE:e} (SI units)",
            c.name(),
            shown(text),
            c.unit()
        ));
    }
    Ok(v)
}

impl RegionTable {
    /// Reads a table from its CSV text; `path` names it in messages.
    ///
    /// Refuses a table without a comment that says where its numbers come from, an unknown,
    /// missing or repeated column, a row with a wrong number of fields, an empty or repeated
    /// region, a number that is not finite and > 0 (or outside [`MIN_VALUE`, `MAX_VALUE`]),
    /// and a table without rows.
    pub fn read(text: &str, path: &str) -> Result<Self, TableError> {
        let located = |(line, column, message): (usize, usize, String)| TableError {
            path: path.to_owned(),
            at: Some((line, column)),
            message,
        };
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let provenance: Vec<String> =
            text.lines().filter_map(comment).filter(|c| !c.is_empty()).map(str::to_owned).collect();
        if provenance.is_empty() {
            return Err(located((
                1,
                1,
                "the table does not say where its numbers come from: the file must state their source in a \
                 comment line (`# source: …`) before the header"
                    .to_owned(),
            )));
        }
        let mut header: Option<Header> = None;
        let mut regions: Vec<Region> = Vec::new();
        let mut seen: HashMap<String, usize> = HashMap::new();
        let mut lines = 0;
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            lines = line;
            if raw.trim().is_empty() || comment(raw).is_some() {
                continue;
            }
            let fields = fields(raw);
            match &header {
                None => header = Some(Header::read(&fields, line).map_err(located)?),
                Some(h) => {
                    let r = h.row(&fields, line, raw, &seen).map_err(located)?;
                    seen.insert(r.name.clone(), line);
                    regions.push(r);
                }
            }
        }
        let end = (lines + 1, 1);
        if header.is_none() {
            let m = "the table has no header: after the comments, a line `region,k,m_H,F` (in any order)";
            return Err(located((end.0, end.1, m.to_owned())));
        }
        if regions.is_empty() {
            let m = "the table has no rows: one line per body region after the header";
            return Err(located((end.0, end.1, m.to_owned())));
        }
        Ok(RegionTable { path: path.to_owned(), provenance, regions })
    }

    /// Reads the table file at `path`: a regular file of at most [`MAX_TABLE_BYTES`] of UTF-8
    /// text (a directory, a device or a FIFO is refused without being opened as a stream; text
    /// that is not UTF-8 is located at its first bad byte), then [`read`](Self::read).
    pub fn from_file(path: &Path) -> Result<Self, TableError> {
        const TABLE: phs_model::FileKind = phs_model::FileKind {
            one: "a body-region table",
            many: "body-region tables",
            max_bytes: MAX_TABLE_BYTES,
            limit: "phs_cli::limits::MAX_TABLE_BYTES",
        };
        let shown = path.display().to_string();
        // the model files' reader: the kind checked before opening and on the handle, a
        // bounded read, a bad byte located
        match phs_model::read_as(path, &TABLE) {
            Ok(text) => Self::read(&text, &shown),
            Err(phs_model::ReadError::Io(message)) => {
                // the message names the path, which the error's own display puts first
                let message = message.strip_prefix(&format!("'{shown}' ")).map_or(message.clone(), str::to_owned);
                Err(TableError { path: shown, at: None, message })
            }
            Err(phs_model::ReadError::Located(d)) => Err(TableError {
                path: shown,
                at: Some((d.line, d.column)),
                message: format!("{}; save the table as UTF-8", d.message),
            }),
        }
    }

    /// The file the table was read from, as given.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The table's comments (each without its `#`), where it says where its numbers come from.
    pub fn provenance(&self) -> &[String] {
        &self.provenance
    }

    /// The regions, in the table's order (never empty).
    pub fn regions(&self) -> &[Region] {
        &self.regions
    }

    /// The region called `name`, if the table has it.
    pub fn region(&self, name: &str) -> Option<&Region> {
        self.regions.iter().find(|r| r.name == name)
    }
}

/// The robot's effective mass `m_R` (kg), checked: finite, > 0, within [`MIN_VALUE`,
/// `MAX_VALUE`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotMass(f64);

/// A robot mass that [`RobotMass::new`] refused.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct InvalidRobotMass {
    /// The value given (kg).
    pub value: f64,
}

impl fmt::Display for InvalidRobotMass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the robot's effective mass m_R must be a finite number of kg > 0 (at most {MAX_VALUE:e}, at least \
             {MIN_VALUE:e}), not {}",
            self.value
        )
    }
}

impl std::error::Error for InvalidRobotMass {}

impl RobotMass {
    /// `kg`, if it is finite, > 0 and within [`MIN_VALUE`, `MAX_VALUE`].
    pub fn new(kg: f64) -> Result<Self, InvalidRobotMass> {
        if (MIN_VALUE..=MAX_VALUE).contains(&kg) { Ok(RobotMass(kg)) } else { Err(InvalidRobotMass { value: kg }) }
    }

    /// The mass (kg).
    pub fn kg(self) -> f64 {
        self.0
    }
}

/// A region's limits for a robot of a given effective mass.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionLimit {
    /// The region's name.
    pub region: String,
    /// Its effective spring constant `k` (N/m).
    pub stiffness: f64,
    /// Its effective mass `m_H` (kg).
    pub human_mass: f64,
    /// Its force limit `F` (N).
    pub force: f64,
    /// The reduced mass `μ = (1/m_H + 1/m_R)⁻¹` of the region and the robot (kg).
    pub reduced_mass: f64,
    /// The energy limit `E = F²/(2k)` (J): the bound on the tank's `E_max`.
    pub energy: f64,
    /// The speed limit `v_max = F/√(μ k)` (m/s).
    pub speed: f64,
}

/// The energy `E = F²/(2k)` (J) a linear spring of stiffness `k` (N/m) holds at the force `F`
/// (N).
pub fn energy_limit(stiffness: f64, force: f64) -> f64 {
    force * force / (2.0 * stiffness)
}

/// The reduced mass `μ = (1/m_H + 1/m_R)⁻¹` (kg) of two masses (kg).
pub fn reduced_mass(human_mass: f64, robot_mass: f64) -> f64 {
    (human_mass.recip() + robot_mass.recip()).recip()
}

/// The speed `v_max = F/√(μ k)` (m/s) whose energy of relative motion `½ μ v²` equals
/// `F²/(2k)`, the energy at which a spring of stiffness `k` (N/m) pushes with the force `F` (N).
pub fn speed_limit(stiffness: f64, force: f64, reduced_mass: f64) -> f64 {
    force / (reduced_mass * stiffness).sqrt()
}

/// Every region's limits for a robot of effective mass `robot_mass`, in the table's order.
///
/// The inputs' ranges (see [`MIN_VALUE`]) keep every number finite and > 0.
pub fn limits(table: &RegionTable, robot_mass: RobotMass) -> Vec<RegionLimit> {
    table
        .regions
        .iter()
        .map(|r| {
            let mu = reduced_mass(r.human_mass, robot_mass.kg());
            RegionLimit {
                region: r.name.clone(),
                stiffness: r.stiffness,
                human_mass: r.human_mass,
                force: r.force,
                reduced_mass: mu,
                energy: energy_limit(r.stiffness, r.force),
                speed: speed_limit(r.stiffness, r.force, mu),
            }
        })
        .collect()
}
