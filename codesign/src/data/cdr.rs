//! A CDR decoder for `sensor_msgs/msg/JointState` (OMG CDR as ROS 2 serialises it: a 4-byte
//! encapsulation header, then the fields aligned to their size from the header's end).
//!
//! Why not the `cdr` crate (0.2): it allocates a string's declared length before checking it
//! against the input, so a corrupt length makes it try to allocate gigabytes; here every length
//! is checked against the bytes left first. Plain CDR (`CDR_BE`/`CDR_LE`) and XCDR2
//! (`CDR2_BE`/`CDR2_LE`, 8-byte values aligned to 4) are read.

/// Why a message is not a `JointState` we can read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub(crate) enum CdrError {
    /// Fewer bytes than the 4-byte encapsulation header.
    #[error("shorter than the 4-byte CDR header")]
    NoHeader,
    /// An encapsulation that is neither plain CDR nor XCDR2.
    #[error("CDR encapsulation {0:#04x}{1:02x} (expected plain CDR or XCDR2)")]
    Encapsulation(u8, u8),
    /// The message ends inside a field.
    #[error("truncated: {wanted} bytes wanted at byte {at}, {left} left")]
    Truncated {
        /// Bytes wanted.
        wanted: usize,
        /// At this byte.
        at: usize,
        /// Bytes left.
        left: usize,
    },
    /// A sequence or string length longer than the rest of the message.
    #[error("{what}: length {n} but only {left} bytes left in the message")]
    Length {
        /// The field.
        what: &'static str,
        /// The declared length.
        n: usize,
        /// Bytes left.
        left: usize,
    },
}

/// The fields of a `JointState` we use.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct JointState {
    /// `header.stamp` in nanoseconds.
    pub stamp_ns: i64,
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
}

struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
    big: bool,
    max_align: usize,
}

impl<'a> Reader<'a> {
    fn align(&mut self, n: usize) -> Result<(), CdrError> {
        let n = n.min(self.max_align);
        // Alignment counts from the end of the 4-byte encapsulation header.
        let off = self.pos - 4;
        let pad = (n - off % n) % n;
        self.take(pad).map(|_| ())
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], CdrError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or_else(|| CdrError::Truncated {
                wanted: n,
                at: self.pos,
                left: self.b.len() - self.pos.min(self.b.len()),
            })?;
        let s = &self.b[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn u32(&mut self) -> Result<u32, CdrError> {
        self.align(4)?;
        let s = self.take(4)?;
        let a = [s[0], s[1], s[2], s[3]];
        Ok(if self.big {
            u32::from_be_bytes(a)
        } else {
            u32::from_le_bytes(a)
        })
    }

    /// A sequence length, checked against the bytes left (each element at least `min` bytes).
    fn len(&mut self, what: &'static str, min: usize) -> Result<usize, CdrError> {
        let n = self.u32()? as usize;
        let left = self.b.len() - self.pos;
        if n.saturating_mul(min) > left {
            return Err(CdrError::Length { what, n, left });
        }
        Ok(n)
    }

    fn string(&mut self, what: &'static str) -> Result<String, CdrError> {
        let n = self.len(what, 1)?;
        let s = self.take(n)?;
        let s = s.strip_suffix(&[0]).unwrap_or(s);
        Ok(String::from_utf8_lossy(s).into_owned())
    }

    fn f64s(&mut self, what: &'static str) -> Result<Vec<f64>, CdrError> {
        let n = self.len(what, 8)?;
        if n > 0 {
            self.align(8)?;
        }
        let s = self.take(8 * n)?;
        Ok(s.chunks_exact(8)
            .map(|c| {
                let a: [u8; 8] = c.try_into().unwrap_or([0; 8]);
                if self.big {
                    f64::from_be_bytes(a)
                } else {
                    f64::from_le_bytes(a)
                }
            })
            .collect())
    }
}

/// Decodes a CDR-serialised `sensor_msgs/msg/JointState`.
pub(crate) fn joint_state(data: &[u8]) -> Result<JointState, CdrError> {
    if data.len() < 4 {
        return Err(CdrError::NoHeader);
    }
    let (big, max_align) = match (data[0], data[1]) {
        (0, 0) => (true, 8),
        (0, 1) => (false, 8),
        (0, 6) => (true, 4),
        (0, 7) => (false, 4),
        (a, b) => return Err(CdrError::Encapsulation(a, b)),
    };
    let mut r = Reader {
        b: data,
        pos: 4,
        big,
        max_align,
    };
    let sec = r.u32()? as i32;
    let nanosec = r.u32()?;
    let _frame = r.string("header.frame_id")?;
    let n = r.len("name", 4)?;
    let mut name = Vec::with_capacity(n);
    for _ in 0..n {
        name.push(r.string("name")?);
    }
    let position = r.f64s("position")?;
    let velocity = r.f64s("velocity")?;
    Ok(JointState {
        stamp_ns: i64::from(sec) * 1_000_000_000 + i64::from(nanosec),
        name,
        position,
        velocity,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Little-endian plain CDR of a JointState (for tests).
    pub(crate) fn encode(stamp: (i32, u32), names: &[&str], pos: &[f64], vel: &[f64]) -> Vec<u8> {
        let mut b = vec![0u8, 1, 0, 0];
        let align = |b: &mut Vec<u8>, n: usize| {
            while !(b.len() - 4).is_multiple_of(n) {
                b.push(0);
            }
        };
        let u32 = |b: &mut Vec<u8>, v: u32| {
            align(b, 4);
            b.extend(v.to_le_bytes());
        };
        let string = |b: &mut Vec<u8>, s: &str| {
            u32(b, s.len() as u32 + 1);
            b.extend(s.as_bytes());
            b.push(0);
        };
        u32(&mut b, stamp.0 as u32);
        u32(&mut b, stamp.1);
        string(&mut b, "base");
        u32(&mut b, names.len() as u32);
        for n in names {
            string(&mut b, n);
        }
        for arr in [pos, vel, &[][..]] {
            u32(&mut b, arr.len() as u32);
            if !arr.is_empty() {
                align(&mut b, 8);
            }
            for v in arr {
                b.extend(v.to_le_bytes());
            }
        }
        b
    }

    #[test]
    fn round_trip_and_truncation() {
        let b = encode((12, 500), &["a", "elbow"], &[0.5, -1.25], &[2.0, 3.0]);
        let j = joint_state(&b).unwrap();
        assert_eq!(j.stamp_ns, 12_000_000_500);
        assert_eq!(j.name, ["a", "elbow"]);
        assert_eq!(j.position, [0.5, -1.25]);
        assert_eq!(j.velocity, [2.0, 3.0]);
        for n in 0..b.len() - 4 {
            let _ = joint_state(&b[..n]);
        }
        let mut huge = b.clone();
        huge[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(matches!(
            joint_state(&huge).unwrap_err(),
            CdrError::Length {
                what: "header.frame_id",
                ..
            }
        ));
        assert_eq!(
            joint_state(&[0, 9, 0, 0]).unwrap_err().to_string(),
            "CDR encapsulation 0x0009 (expected plain CDR or XCDR2)"
        );
    }
}
