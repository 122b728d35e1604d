//! Grashof classification: which links of a four-bar can turn fully.

/// One of the four links of a four-bar.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Link {
    /// The fixed link `A0 B0`.
    Ground,
    /// The input link `A0 A`.
    Crank,
    /// The floating link `A B` carrying the coupler point.
    Coupler,
    /// The output link `B0 B`.
    Rocker,
}

impl Link {
    /// Lower-case name (`ground`, `crank`, `coupler`, `rocker`).
    pub fn name(&self) -> &'static str {
        match self {
            Link::Ground => "ground",
            Link::Crank => "crank",
            Link::Coupler => "coupler",
            Link::Rocker => "rocker",
        }
    }
}

/// Grashof class of a four-bar, named from the input (crank) side first.
///
/// With `s` the shortest and `l` the longest link and `p`, `q` the other two, the
/// linkage is Grashof when `s + l < p + q` (the shortest link turns fully relative to
/// the others); the class then follows from which link is the shortest.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Grashof {
    /// Shortest link is the crank: the input turns fully, the output rocks.
    CrankRocker,
    /// Shortest link is the ground: input and output both turn fully.
    DoubleCrank,
    /// Shortest link is the coupler: input and output both rock.
    DoubleRocker,
    /// Shortest link is the rocker: the input rocks, the output turns fully.
    RockerCrank,
    /// Non-Grashof (`s + l > p + q`): no link turns fully relative to another.
    TripleRocker {
        /// The longest link (the first of Ground, Crank, Coupler, Rocker on a tie).
        longest: Link,
    },
    /// `s + l = p + q` (within tolerance): the branches touch at a flattened position.
    ChangePoint,
}

impl Grashof {
    /// Relative tolerance on `s + l - (p + q)`, as a fraction of the longest link,
    /// below which a linkage counts as a change point.
    pub const CHANGE_POINT_TOLERANCE: f64 = 1e-9;

    /// Classify link lengths (ground `l1`, crank `l2`, coupler `l3`, rocker `l4`).
    pub fn classify(ground: f64, crank: f64, coupler: f64, rocker: f64) -> Grashof {
        let links = [
            (Link::Ground, ground),
            (Link::Crank, crank),
            (Link::Coupler, coupler),
            (Link::Rocker, rocker),
        ];
        let mut shortest = links[0];
        let mut longest = links[0];
        for &link in &links[1..] {
            if link.1 < shortest.1 {
                shortest = link;
            }
            if link.1 > longest.1 {
                longest = link;
            }
        }
        let total: f64 = links.iter().map(|l| l.1).sum();
        let s_plus_l = shortest.1 + longest.1;
        let p_plus_q = total - s_plus_l;
        let tol = Self::CHANGE_POINT_TOLERANCE * longest.1;
        if (s_plus_l - p_plus_q).abs() <= tol {
            Grashof::ChangePoint
        } else if s_plus_l > p_plus_q {
            Grashof::TripleRocker { longest: longest.0 }
        } else {
            // Two equal shortest links cannot be strictly Grashof, so `shortest` is unique.
            match shortest.0 {
                Link::Ground => Grashof::DoubleCrank,
                Link::Crank => Grashof::CrankRocker,
                Link::Coupler => Grashof::DoubleRocker,
                Link::Rocker => Grashof::RockerCrank,
            }
        }
    }

    /// The class name used in reports and library files (DESIGN contract).
    pub fn name(&self) -> &'static str {
        match self {
            Grashof::CrankRocker => "crank-rocker",
            Grashof::DoubleCrank => "double-crank",
            Grashof::DoubleRocker => "double-rocker",
            Grashof::RockerCrank => "rocker-crank",
            Grashof::TripleRocker { .. } => "triple-rocker",
            Grashof::ChangePoint => "change-point",
        }
    }

    /// True for the four strict Grashof classes (two circuits); false for triple
    /// rockers and change points.
    pub fn is_grashof(&self) -> bool {
        !matches!(self, Grashof::TripleRocker { .. } | Grashof::ChangePoint)
    }

    /// True when the input link turns fully (crank-rocker, double-crank).
    pub fn input_is_crank(&self) -> bool {
        matches!(self, Grashof::CrankRocker | Grashof::DoubleCrank)
    }
}

impl std::fmt::Display for Grashof {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for Grashof {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_follow_the_shortest_link() {
        assert_eq!(
            Grashof::classify(11.0, 6.0, 8.0, 10.0),
            Grashof::CrankRocker
        );
        assert_eq!(Grashof::classify(2.0, 4.0, 5.0, 4.5), Grashof::DoubleCrank);
        assert_eq!(Grashof::classify(5.0, 4.5, 2.0, 4.0), Grashof::DoubleRocker);
        assert_eq!(Grashof::classify(5.0, 4.5, 4.0, 2.0), Grashof::RockerCrank);
        assert_eq!(
            Grashof::classify(3.0, 1.0, 2.0, 1.6),
            Grashof::TripleRocker {
                longest: Link::Ground
            }
        );
        assert_eq!(
            Grashof::classify(2.0, 2.5, 1.2, 4.2),
            Grashof::TripleRocker {
                longest: Link::Rocker
            }
        );
        assert_eq!(Grashof::classify(2.0, 2.0, 1.0, 3.0), Grashof::ChangePoint);
        // Parallelogram.
        assert_eq!(Grashof::classify(3.0, 1.0, 3.0, 1.0), Grashof::ChangePoint);
    }

    #[test]
    fn change_point_tolerance_is_relative() {
        let k = 1e6;
        assert_eq!(
            Grashof::classify(2.0 * k, 2.0 * k, 1.0 * k, 3.0 * k * (1.0 + 1e-12)),
            Grashof::ChangePoint
        );
        assert_ne!(
            Grashof::classify(2.0, 2.0, 1.0, 3.0 * (1.0 + 1e-6)),
            Grashof::ChangePoint
        );
    }

    #[test]
    fn names_are_the_contract_strings() {
        let names: Vec<_> = [
            Grashof::CrankRocker,
            Grashof::DoubleCrank,
            Grashof::DoubleRocker,
            Grashof::RockerCrank,
            Grashof::TripleRocker {
                longest: Link::Coupler,
            },
            Grashof::ChangePoint,
        ]
        .iter()
        .map(|g| g.name())
        .collect();
        assert_eq!(
            names,
            [
                "crank-rocker",
                "double-crank",
                "double-rocker",
                "rocker-crank",
                "triple-rocker",
                "change-point"
            ]
        );
        assert_eq!(
            serde_json::to_string(&Grashof::DoubleRocker)
                .ok()
                .as_deref(),
            Some("\"double-rocker\"")
        );
    }
}
