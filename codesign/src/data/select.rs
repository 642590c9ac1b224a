//! Choosing one DoF's time, position and velocity channels from a [`Recording`].
//!
//! Channels are chosen by name or by 1-based index ([`ColumnRef`]). A name matches a channel's
//! name (`Time` for a header `Time ( s )`) or its full header text, exactly, or else ignoring
//! case if only one channel matches. Defaults ([`Selection`] fields left `None`):
//! - time: the first channel named `t`, `time`, `timestamp` or `times` (any case); in text
//!   without a header, column 1;
//! - position: the channel `q`; else, when exactly one channel besides the time (and the
//!   velocity) holds numbers only, that one (a `t,angle_deg` file; noted in the notes of
//!   [`Recording::select_noted`]); with several, an error listing them; in text without a
//!   header, column 2;
//! - velocity: the channel `qdot` if there is one, else none (the caller estimates it).

use std::str::FromStr;

use super::{DataError, Recording};

/// A channel by name or by 1-based index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ColumnRef {
    /// By name (or full header text).
    Name(String),
    /// By 1-based position.
    Index(usize),
}

impl FromStr for ColumnRef {
    type Err = std::convert::Infallible;

    /// A positive integer is an index, anything else a name.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s.trim().parse::<usize>() {
            Ok(i) if i >= 1 => ColumnRef::Index(i),
            _ => ColumnRef::Name(s.to_string()),
        })
    }
}

impl std::fmt::Display for ColumnRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ColumnRef::Name(n) => write!(f, "{n}"),
            ColumnRef::Index(i) => write!(f, "{i}"),
        }
    }
}

/// Which channels make the series (see the [module docs](self) for the defaults).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Selection {
    /// Time (s).
    pub time: Option<ColumnRef>,
    /// Position.
    pub q: Option<ColumnRef>,
    /// Velocity.
    pub qdot: Option<ColumnRef>,
}

/// One DoF's series as recorded: validated by [`Series::new`] (finite values, equal lengths,
/// time never going back; equal times are allowed here and merged by [`super::prepare()`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Times (s).
    pub t: Vec<f64>,
    /// Positions, in the file's unit.
    pub q: Vec<f64>,
    /// Velocities, where a channel was chosen.
    pub qdot: Option<Vec<f64>>,
    /// The time channel's name.
    pub time_name: String,
    /// The position channel's name.
    pub q_name: String,
    /// The velocity channel's name.
    pub qdot_name: Option<String>,
    /// The position's unit, where the file says.
    pub q_unit: Option<String>,
    /// The velocity's unit, where the file says.
    pub qdot_unit: Option<String>,
}

const TIME_NAMES: [&str; 4] = ["t", "time", "timestamp", "times"];

impl Recording {
    /// The index of a channel by name or 1-based index.
    pub fn find(&self, r: &ColumnRef) -> Result<usize, DataError> {
        let missing = |name: String| DataError::MissingChannel {
            kind: self.kind(),
            name,
            available: self.available(),
        };
        match r {
            ColumnRef::Index(i) => {
                if *i >= 1 && *i <= self.channels().len() {
                    Ok(i - 1)
                } else {
                    Err(missing(format!("{i} (index)")))
                }
            }
            ColumnRef::Name(n) => {
                let chans = self.channels();
                let exact: Vec<usize> = (0..chans.len())
                    .filter(|&i| chans[i].name == *n || chans[i].label.as_deref() == Some(n))
                    .collect();
                let found = if exact.is_empty() {
                    (0..chans.len())
                        .filter(|&i| {
                            chans[i].name.eq_ignore_ascii_case(n)
                                || chans[i]
                                    .label
                                    .as_deref()
                                    .is_some_and(|l| l.eq_ignore_ascii_case(n))
                        })
                        .collect()
                } else {
                    exact
                };
                match found.as_slice() {
                    [] => Err(missing(n.clone())),
                    [i] => Ok(*i),
                    many => Err(DataError::AmbiguousChannel {
                        kind: self.kind(),
                        name: n.clone(),
                        positions: many
                            .iter()
                            .map(|i| (i + 1).to_string())
                            .collect::<Vec<_>>()
                            .join(", "),
                    }),
                }
            }
        }
    }

    fn default_time(&self) -> Result<usize, DataError> {
        if !self.has_names() {
            return self.find(&ColumnRef::Index(1));
        }
        for want in TIME_NAMES {
            if let Some(i) = self
                .channels()
                .iter()
                .position(|c| c.name.eq_ignore_ascii_case(want))
            {
                return Ok(i);
            }
        }
        Err(DataError::MissingChannel {
            kind: self.kind(),
            name: "t".into(),
            available: format!("{}; choose the time with --time", self.available()),
        })
    }

    /// The default position: `q`, else the only numeric channel besides the time `ti` and
    /// the velocity `di`, with a note saying so.
    fn default_q(
        &self,
        ti: usize,
        di: Option<usize>,
    ) -> Result<(usize, Option<String>), DataError> {
        let named = self.find(&ColumnRef::Name("q".into()));
        if let Ok(i) = named {
            return Ok((i, None));
        }
        let chans = self.channels();
        let numeric: Vec<usize> = (0..chans.len())
            .filter(|&i| i != ti && Some(i) != di && chans[i].bad.is_none())
            .collect();
        match numeric.as_slice() {
            [] => Err(named.unwrap_err()),
            [i] => Ok((
                *i,
                Some(format!(
                    "position: {} '{}', the only numeric {} besides the time '{}'",
                    self.kind(),
                    chans[*i].name,
                    self.kind(),
                    chans[ti].name
                )),
            )),
            many => Err(DataError::WhichPosition {
                kind: self.kind(),
                time: chans[ti].name.clone(),
                candidates: many
                    .iter()
                    .map(|&i| chans[i].name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            }),
        }
    }

    /// The series of a selection (see the [module docs](self)).
    pub fn select(&self, sel: &Selection) -> Result<Series, DataError> {
        self.select_noted(sel).map(|(s, _)| s)
    }

    /// [`Recording::select`], with what the selection chose by itself that a user should
    /// know (the position taken as the only numeric column).
    pub fn select_noted(&self, sel: &Selection) -> Result<(Series, Vec<String>), DataError> {
        let ti = match &sel.time {
            Some(r) => self.find(r)?,
            None => self.default_time()?,
        };
        let di = match &sel.qdot {
            Some(r) => Some(self.find(r)?),
            None => self.channels().iter().position(|c| c.name == "qdot"),
        };
        let mut notes = Vec::new();
        let qi = match &sel.q {
            Some(r) => self.find(r)?,
            None if !self.has_names() => self.find(&ColumnRef::Index(2))?,
            None => {
                let (i, note) = self.default_q(ti, di)?;
                notes.extend(note);
                i
            }
        };
        let chans = self.channels();
        let t = self.values(ti)?.to_vec();
        let q = self.values(qi)?.to_vec();
        let qdot = di
            .map(|d| self.values(d).map(<[f64]>::to_vec))
            .transpose()?;
        let names = SeriesNames {
            time: chans[ti].name.clone(),
            q: chans[qi].name.clone(),
            qdot: di.map(|d| chans[d].name.clone()),
            q_unit: chans[qi].unit.clone(),
            qdot_unit: di.and_then(|d| chans[d].unit.clone()),
        };
        let series = Series::new(t, q, qdot, names).map_err(|e| {
            let channel = |role| match role {
                Role::Time => ti,
                Role::Q => qi,
                Role::Qdot => di.unwrap_or(qi),
            };
            match e {
                SeriesError::NotFinite {
                    role, index, value, ..
                } => DataError::BadValue {
                    at: self.location(channel(role), index),
                    problem: format!("{value} is not finite"),
                },
                SeriesError::Lengths {
                    role,
                    time_len,
                    len,
                    ..
                } => DataError::LengthMismatch {
                    kind: self.kind(),
                    a: chans[channel(role)].name.clone(),
                    na: len,
                    b: chans[ti].name.clone(),
                    nb: time_len,
                },
                SeriesError::TimeGoesBack {
                    index,
                    value,
                    previous,
                    ..
                } => DataError::TimeNotIncreasing {
                    at: self.location(ti, index),
                    value,
                    previous,
                },
            }
        })?;
        Ok((series, notes))
    }
}

/// The names and units of a series' channels (a file's header, or what a caller with arrays
/// calls them).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SeriesNames {
    /// The time channel's name.
    pub time: String,
    /// The position channel's name.
    pub q: String,
    /// The velocity channel's name (`qdot` where a velocity is given without one).
    pub qdot: Option<String>,
    /// The position's unit, where known.
    pub q_unit: Option<String>,
    /// The velocity's unit, where known.
    pub qdot_unit: Option<String>,
}

/// A channel of a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The time.
    Time,
    /// The position.
    Q,
    /// The velocity.
    Qdot,
}

/// Why arrays do not make a [`Series`], by 0-based index into them (a reader names the file's
/// line instead: [`Recording::select`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SeriesError {
    /// A NaN or infinite value.
    #[error("{name}[{index}] is {value}: every value must be finite")]
    NotFinite {
        /// Which channel.
        role: Role,
        /// Its name.
        name: String,
        /// 0-based index of the value.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A position or velocity of another length than the time.
    #[error("{time} and {name} differ in length ({time_len} and {len})")]
    Lengths {
        /// Which channel.
        role: Role,
        /// The time's name.
        time: String,
        /// The channel's name.
        name: String,
        /// The time's length.
        time_len: usize,
        /// The channel's length.
        len: usize,
    },
    /// A time before the one before it.
    #[error("{time}[{index}] = {value} comes before {time}[{}] = {previous}: time must not go back", index - 1)]
    TimeGoesBack {
        /// The time's name.
        time: String,
        /// 0-based index of the value (at least 1).
        index: usize,
        /// The value.
        value: f64,
        /// The value before it.
        previous: f64,
    },
}

impl Series {
    /// The one way to a series: checks that every value is finite, that the position (and the
    /// velocity, where given) has the time's length, and that time never goes back (equal
    /// times are allowed and merged by [`super::prepare()`]).
    ///
    /// ```
    /// use codesign::data::{Series, SeriesNames};
    /// let names = SeriesNames { time: "t".into(), q: "q".into(), ..SeriesNames::default() };
    /// let s = Series::new(vec![0.0, 0.1], vec![1.0, 0.5], None, names.clone()).unwrap();
    /// assert_eq!(s.q_name, "q");
    /// let e = Series::new(vec![0.0, f64::NAN], vec![1.0, 0.5], None, names).unwrap_err();
    /// assert_eq!(e.to_string(), "t[1] is NaN: every value must be finite");
    /// ```
    pub fn new(
        t: Vec<f64>,
        q: Vec<f64>,
        qdot: Option<Vec<f64>>,
        names: SeriesNames,
    ) -> Result<Series, SeriesError> {
        let qdot_name = qdot
            .as_ref()
            .map(|_| names.qdot.clone().unwrap_or_else(|| "qdot".into()));
        let channels = [
            (Role::Time, &names.time, Some(&t)),
            (Role::Q, &names.q, Some(&q)),
            (
                Role::Qdot,
                qdot_name.as_ref().unwrap_or(&names.q),
                qdot.as_ref(),
            ),
        ];
        for (role, name, values) in channels {
            let Some(v) = values else { continue };
            if let Some((index, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(SeriesError::NotFinite {
                    role,
                    name: name.clone(),
                    index,
                    value,
                });
            }
        }
        for (role, name, values) in &channels[1..] {
            if let Some(v) = values
                && v.len() != t.len()
            {
                return Err(SeriesError::Lengths {
                    role: *role,
                    time: names.time.clone(),
                    name: (*name).clone(),
                    time_len: t.len(),
                    len: v.len(),
                });
            }
        }
        if let Some(i) = t.windows(2).position(|w| w[1] < w[0]) {
            return Err(SeriesError::TimeGoesBack {
                time: names.time.clone(),
                index: i + 1,
                value: t[i + 1],
                previous: t[i],
            });
        }
        Ok(Series {
            t,
            q,
            qdot,
            time_name: names.time,
            q_name: names.q,
            qdot_name,
            q_unit: names.q_unit,
            qdot_unit: names.qdot_unit,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(s: &str) -> Recording {
        Recording::parse_text("x", s.as_bytes()).unwrap()
    }

    #[test]
    fn names_indices_and_defaults() {
        let r = rec("Time ( s ),Q,qdot\n0,1,0\n1,2,0\n2,3,0\n3,4,0\n");
        let s = r.select(&Selection::default()).unwrap();
        assert_eq!(s.time_name, "Time");
        assert_eq!(s.q, vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(s.qdot_name.as_deref(), Some("qdot"));
        let s = r
            .select(&Selection {
                time: Some("Time ( s )".parse().unwrap()),
                q: Some("2".parse().unwrap()),
                qdot: None,
            })
            .unwrap();
        assert_eq!(s.q_name, "Q");
        let e = r
            .select(&Selection {
                q: Some("angle".parse().unwrap()),
                ..Selection::default()
            })
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "no column 'angle' (columns: Time 'Time ( s )', Q, qdot)"
        );
        let e = r
            .select(&Selection {
                q: Some(ColumnRef::Index(7)),
                ..Selection::default()
            })
            .unwrap_err();
        assert!(e.to_string().contains("no column '7 (index)'"), "{e}");
    }

    #[test]
    fn time_going_back_and_ambiguity() {
        let r = rec("t,q\n0,1\n0.1,2\n0.1,3\n0.05,3\n0.3,3\n");
        let e = r.select(&Selection::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 5, column 't': time 0.05 does not increase (previous 0.1)"
        );
        let r = rec("t,q,Q\n0,1,1\n1,2,1\n2,3,1\n3,3,1\n");
        assert!(r.select(&Selection::default()).is_ok());
        let e = r
            .select(&Selection {
                q: Some(ColumnRef::Name("Q".into())),
                ..Selection::default()
            })
            .map(|s| s.q_name);
        assert_eq!(e.unwrap(), "Q");
        let r = rec("t,a,a\n0,1,1\n1,2,1\n2,3,1\n3,3,1\n");
        let e = r
            .select(&Selection {
                q: Some(ColumnRef::Name("a".into())),
                ..Selection::default()
            })
            .unwrap_err();
        assert!(matches!(e, DataError::AmbiguousChannel { .. }), "{e}");
    }

    #[test]
    fn one_numeric_column_besides_the_time_is_the_position() {
        let r = rec("t,angle_deg\n0,1\n1,2\n2,3\n3,4\n");
        let (s, notes) = r.select_noted(&Selection::default()).unwrap();
        assert_eq!(s.q_name, "angle_deg");
        assert_eq!(s.q, vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(
            notes,
            ["position: column 'angle_deg', the only numeric column besides the time 't'"]
        );
        // text columns and the velocity do not count
        let r = rec("time,flag,angle,qdot\n0,False,1,0\n1,False,2,0\n2,True,3,0\n3,False,4,0\n");
        let (s, notes) = r.select_noted(&Selection::default()).unwrap();
        assert_eq!(
            (s.q_name.as_str(), s.qdot_name.as_deref()),
            ("angle", Some("qdot"))
        );
        assert_eq!(notes.len(), 1);
        // a column named q needs no note
        let (_, notes) = rec("t,q,x\n0,1,0\n1,2,0\n2,3,0\n3,4,0\n")
            .select_noted(&Selection::default())
            .unwrap();
        assert!(notes.is_empty());
        // several: an error listing them and saying --q
        let e = rec("t,angle,angleD,position\n0,1,0,0\n1,2,0,0\n2,3,0,0\n3,4,0,0\n")
            .select(&Selection::default())
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "no column 'q', and several numeric columns besides the time 't': angle, angleD, \
             position; choose the position with q"
        );
        let flags = |f: crate::options::Field| format!("--{}", f.name());
        assert!(e.render(&flags).ends_with("choose the position with --q"));
        // none: the plain missing-column error
        let e = rec("t,qdot\n0,1\n1,2\n2,3\n3,4\n")
            .select(&Selection::default())
            .unwrap_err();
        assert!(matches!(e, DataError::MissingChannel { .. }), "{e}");
    }

    #[test]
    fn series_are_checked_in_one_place_for_arrays_and_files() {
        let names = SeriesNames {
            time: "t".into(),
            q: "angle".into(),
            qdot: Some("rate".into()),
            ..SeriesNames::default()
        };
        let new = |t: Vec<f64>, q: Vec<f64>, d: Option<Vec<f64>>| {
            Series::new(t, q, d, names.clone())
                .map(|_| ())
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            new(vec![0.0, 1.0], vec![0.0, f64::INFINITY], None),
            "angle[1] is inf: every value must be finite"
        );
        assert_eq!(
            new(vec![0.0, 1.0], vec![0.0, 1.0], Some(vec![0.0])),
            "t and rate differ in length (2 and 1)"
        );
        assert_eq!(
            new(vec![0.0, 1.0, 0.5], vec![0.0; 3], None),
            "t[2] = 0.5 comes before t[1] = 1: time must not go back"
        );
        let s = Series::new(
            vec![0.0, 0.0, 1.0],
            vec![1.0; 3],
            Some(vec![0.0; 3]),
            names.clone(),
        )
        .unwrap();
        assert_eq!(s.qdot_name.as_deref(), Some("rate"));
        // A file's columns go through the same checks, located at the file's lines.
        let r = rec("t,q,qdot\n0,1,0\n1,2,0\n0.5,3,0\n");
        assert_eq!(
            r.select(&Selection::default()).unwrap_err().to_string(),
            "line 4, column 't': time 0.5 does not increase (previous 1)"
        );
    }
}
