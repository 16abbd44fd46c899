//! Which channels (columns) of a profile file are the left and right wheel paths.
//!
//! # Names
//!
//! A channel's name is what the file calls it: ERD `SHORTNAM` and `LONGNAME`
//! (both are looked at), the CSV header (`left_m`, `right_m`, `elevation_m`).
//! [`side_of`] reads a name case-insensitively as
//!
//! - **left**: it contains `left` or `lwp` (so `Left`, `LEFT_ELEV`, `Left
//!   Elevation`, `left wheel path`, `LWP`, `lwp_mm`), or has a word `l`, `lt`,
//!   `lft` (words split at anything not a letter or digit: `L`, `Elev_L`, `LT prof`);
//! - **right**: likewise `right`, `rwp`, or a word `r`, `rt`, `rgt`;
//! - a name that says both, or neither (`Center`, `Laser 3`), says nothing.
//!
//! # Choosing
//!
//! [`ChannelChoice`] holds what the user asked for (`--left-channel`,
//! `--right-channel`: a 1-based channel number or a name, matched
//! case-insensitively against each name the file gives the channel).
//! [`choose`] then decides, in this order:
//!
//! 1. a file with one channel: a one-track profile (a choice must name that channel);
//! 2. a side the user named is that channel;
//! 3. a side not named by the user is the one channel whose name says that side
//!    (if several do, the first, with a note);
//! 4. with two channels, a side still open is the other channel (with a note
//!    when the names said only one side, e.g. `Right` and `Other`);
//! 5. with no user choice and names that say neither side, channels 1 and 2 are
//!    left and right (the ERD convention), with a note if the file has more or
//!    if both channels have names (`IWP`, `OWP`: a side the names do not give);
//! 6. anything else (e.g. three channels, only one named by side) is refused:
//!    guessing a wheel path would be a wrong answer, not a doubtful one.
//!
//! When the file has more than two channels, or the tracks are not channels 1
//! and 2 in that order, a note says which channels were used.

use std::fmt;
use std::str::FromStr;

use super::ParseError;

/// One channel, as the user names it: a 1-based number or a name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Channel {
    /// 1-based channel (column) number, counting elevation channels only.
    Index(usize),
    /// A name, matched case-insensitively against the file's channel names.
    Name(String),
}

impl FromStr for Channel {
    type Err = String;

    /// `3` is channel 3; anything else non-empty is a name.
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.trim();
        if s.is_empty() {
            return Err("expected a channel number (1, 2, …) or a channel name".into());
        }
        match s.parse::<usize>() {
            Ok(0) => Err("expected a channel number ≥ 1 (channels count from 1)".into()),
            Ok(i) => Ok(Channel::Index(i)),
            Err(_) => Ok(Channel::Name(s.to_string())),
        }
    }
}

impl fmt::Display for Channel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Channel::Index(i) => write!(f, "{i}"),
            Channel::Name(n) => write!(f, "{n}"),
        }
    }
}

/// Which channels to take as the wheel paths; `None`: decide from the names.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ChannelChoice {
    /// The left wheel path (`--left-channel`).
    pub left: Option<Channel>,
    /// The right wheel path (`--right-channel`).
    pub right: Option<Channel>,
}

impl ChannelChoice {
    /// No choice: the names (or the order) decide.
    pub fn auto() -> Self {
        ChannelChoice::default()
    }

    /// Whether the user chose anything.
    pub fn is_auto(&self) -> bool {
        self.left.is_none() && self.right.is_none()
    }
}

/// A wheel path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The left wheel path.
    Left,
    /// The right wheel path.
    Right,
}

impl Side {
    fn word(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    fn flag(self) -> &'static str {
        match self {
            Side::Left => "--left-channel",
            Side::Right => "--right-channel",
        }
    }
}

/// Which wheel path a channel name designates, if any (see the module docs).
pub fn side_of(name: &str) -> Option<Side> {
    let lower = name.to_lowercase();
    let has_word = |set: &[&str]| {
        lower
            .split(|c: char| !c.is_alphanumeric())
            .any(|w| set.contains(&w))
    };
    let left = lower.contains("left") || lower.contains("lwp") || has_word(&["l", "lt", "lft"]);
    let right = lower.contains("right") || lower.contains("rwp") || has_word(&["r", "rt", "rgt"]);
    match (left, right) {
        (true, false) => Some(Side::Left),
        (false, true) => Some(Side::Right),
        _ => None,
    }
}

/// A channel of a file: the names it is given there (any number, maybe none).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ChannelInfo {
    /// Names (ERD SHORTNAM and LONGNAME, a CSV column), empty ones left out.
    pub names: Vec<String>,
}

impl ChannelInfo {
    fn label(&self) -> String {
        self.names.join(" / ")
    }

    fn side(&self) -> Option<Side> {
        side_of(&self.names.join(" "))
    }
}

/// The channels picked: one (`[c]`, a one-track file) or two (`[left, right]`),
/// 0-based, and notes saying what was picked when that is not obvious.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Chosen {
    /// 0-based channel indices: `[c]` or `[left, right]`.
    pub channels: Vec<usize>,
    /// What was chosen and why, for stderr and JSON (empty when obvious).
    pub notes: Vec<String>,
}

/// `1 `Left`, 2 `Center`, 3 `Right`` — the channels of a file, for messages.
pub fn list(channels: &[ChannelInfo]) -> String {
    channels
        .iter()
        .enumerate()
        .map(|(i, c)| describe(i, c))
        .collect::<Vec<_>>()
        .join(", ")
}

fn describe(i: usize, c: &ChannelInfo) -> String {
    if c.names.is_empty() {
        format!("{} (unnamed)", i + 1)
    } else {
        format!("{} `{}`", i + 1, c.label())
    }
}

/// Resolve one user reference to a 0-based channel.
fn resolve(
    want: &Channel,
    side: Side,
    channels: &[ChannelInfo],
    line: usize,
) -> Result<usize, ParseError> {
    let n = channels.len();
    let found = match want {
        Channel::Index(i) => (*i >= 1 && *i <= n).then(|| i - 1),
        Channel::Name(name) => channels.iter().position(|c| {
            c.names
                .iter()
                .any(|m| m.trim().eq_ignore_ascii_case(name.trim()))
        }),
    };
    found.ok_or_else(|| {
        ParseError::new(
            line,
            side.flag(),
            Some(&want.to_string()),
            format!("one of the file's {n} channel(s): {}", list(channels)),
        )
    })
}

/// Pick the wheel-path channels of a file with `channels` (see the module
/// docs). `line` is where the channel names are (for errors).
pub fn choose(
    channels: &[ChannelInfo],
    choice: &ChannelChoice,
    line: usize,
) -> Result<Chosen, ParseError> {
    let n = channels.len();
    let mut notes = Vec::new();
    let user_left = match &choice.left {
        Some(c) => Some(resolve(c, Side::Left, channels, line)?),
        None => None,
    };
    let user_right = match &choice.right {
        Some(c) => Some(resolve(c, Side::Right, channels, line)?),
        None => None,
    };
    if n == 1 {
        // Whatever was chosen resolved to channel 1: a one-track profile.
        return Ok(Chosen {
            channels: vec![0],
            notes,
        });
    }
    let by_name = |side: Side, other: Option<usize>, notes: &mut Vec<String>| {
        let hits: Vec<usize> = (0..n)
            .filter(|&i| Some(i) != other && channels[i].side() == Some(side))
            .collect();
        if hits.len() > 1 {
            notes.push(format!(
                "channels {} are all named {}; channel {} is used as the {} track (choose with {})",
                hits.iter()
                    .map(|i| (i + 1).to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                side.word(),
                hits[0] + 1,
                side.word(),
                side.flag()
            ));
        }
        hits.first().copied()
    };
    let mut left = user_left;
    let mut right = user_right;
    if left.is_none() {
        left = by_name(Side::Left, right, &mut notes);
    }
    if right.is_none() {
        right = by_name(Side::Right, left, &mut notes);
    }
    let (left, right) = match (left, right) {
        (Some(l), Some(r)) => (l, r),
        (None, None) if choice.is_auto() => {
            // Named, but not by side (`IWP`/`OWP`: inner and outer depend on the
            // side of the road traffic keeps to): file order decides, said aloud.
            if n == 2 && channels.iter().all(|c| !c.names.is_empty()) {
                notes.push(format!(
                    "no channel name says left or right ({}, {}): channel 1 is taken as the left track and channel 2 as the right (the ERD order); choose with --left-channel/--right-channel{}",
                    describe(0, &channels[0]),
                    describe(1, &channels[1]),
                    if channels.iter().flat_map(|c| &c.names).any(|m| {
                        let m = m.to_lowercase();
                        m.contains("iwp") || m.contains("owp") || m.contains("inner") || m.contains("outer")
                    }) {
                        " (the outer wheel path is the right one where traffic keeps right, the left one where it keeps left)"
                    } else {
                        ""
                    }
                ));
            }
            (0, 1)
        }
        (Some(l), None) if n == 2 => {
            if choice.is_auto() {
                notes.push(format!(
                    "only channel {} is named by side ({}); channel {} is taken as the right track",
                    l + 1,
                    describe(l, &channels[l]),
                    2 - l
                ));
            }
            (l, 1 - l)
        }
        (None, Some(r)) if n == 2 => {
            if choice.is_auto() {
                notes.push(format!(
                    "only channel {} is named by side ({}); channel {} is taken as the left track",
                    r + 1,
                    describe(r, &channels[r]),
                    2 - r
                ));
            }
            (1 - r, r)
        }
        (l, _) => {
            let missing = if l.is_none() { Side::Left } else { Side::Right };
            return Err(ParseError::new(
                line,
                missing.flag(),
                None,
                format!(
                    "a {} channel: no channel name says {}; choose one of the {n} channels with {}: {}",
                    missing.word(),
                    missing.word(),
                    missing.flag(),
                    list(channels)
                ),
            ));
        }
    };
    if left == right {
        notes.push(format!("channel {} is used for both wheel paths", left + 1));
    }
    if n > 2 || (left, right) != (0, 1) {
        notes.push(format!(
            "channels used: left = {}, right = {} (the file has {n}: {})",
            describe(left, &channels[left]),
            describe(right, &channels[right]),
            list(channels)
        ));
    }
    Ok(Chosen {
        channels: vec![left, right],
        notes,
    })
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    fn info(names: &[&str]) -> Vec<ChannelInfo> {
        names
            .iter()
            .map(|n| ChannelInfo {
                names: if n.is_empty() {
                    vec![]
                } else {
                    vec![n.to_string()]
                },
            })
            .collect()
    }

    #[test]
    fn sides_from_names() {
        for l in [
            "Left",
            "LEFT",
            "Left Elevation",
            "left wheel path",
            "LWP",
            "lwp_mm",
            "L",
            "Elev_L",
            "LT prof",
            "Lft",
        ] {
            assert_eq!(side_of(l), Some(Side::Left), "{l}");
        }
        for r in [
            "Right",
            "rwp",
            "Elevation RT",
            "R",
            "right wheel path",
            "RGT",
        ] {
            assert_eq!(side_of(r), Some(Side::Right), "{r}");
        }
        for none in ["Altitude", "center", "Laser 3", "Left Right", "", "Lane"] {
            assert_eq!(side_of(none), None, "{none}");
        }
    }

    #[test]
    fn choosing() {
        let auto = ChannelChoice::auto();
        let c = choose(&info(&["Right", "Left"]), &auto, 3).unwrap();
        assert_eq!(c.channels, vec![1, 0]);
        assert!(!c.notes.is_empty());
        let c = choose(&info(&["", ""]), &auto, 3).unwrap();
        assert_eq!((c.channels, c.notes.len()), (vec![0, 1], 0));
        // Names that give no side: file order, said in a note (inner and outer
        // wheel paths depend on the side traffic keeps to).
        let c = choose(&info(&["IWP", "OWP"]), &auto, 3).unwrap();
        assert_eq!(c.channels, vec![0, 1]);
        assert!(
            c.notes.len() == 1
                && c.notes[0].contains("no channel name says left or right")
                && c.notes[0].contains("traffic keeps right"),
            "{:?}",
            c.notes
        );
        let c = choose(&info(&["Right", "Other"]), &auto, 3).unwrap();
        assert_eq!(c.channels, vec![1, 0]);
        let c = choose(&info(&["Left", "Center", "Right"]), &auto, 3).unwrap();
        assert_eq!(c.channels, vec![0, 2]);
        assert!(c.notes[0].contains("channels used"), "{:?}", c.notes);
        let c = choose(&info(&["a", "b", "c"]), &auto, 3).unwrap();
        assert_eq!(c.channels, vec![0, 1]);
        assert!(choose(&info(&["Right", "b", "c"]), &auto, 3).is_err());
        let pick = ChannelChoice {
            left: Some("3".parse().unwrap()),
            right: Some("center".parse().unwrap()),
        };
        let c = choose(&info(&["Left", "Center", "Right"]), &pick, 3).unwrap();
        assert_eq!(c.channels, vec![2, 1]);
        let bad = ChannelChoice {
            left: Some("Middle".parse().unwrap()),
            right: None,
        };
        let e = choose(&info(&["Left", "Center", "Right"]), &bad, 4).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (4, "--left-channel"));
        assert!(e.expected.contains("2 `Center`"), "{}", e.expected);
        assert!("0".parse::<Channel>().is_err());
    }
}
