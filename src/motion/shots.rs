//! The shots of a clip: an edited broadcast cuts from one camera to another, and nothing may
//! be interpolated or tracked across a cut (the two sides are different views). The project's
//! optional `video.shot_cuts` lists the frames where a new shot begins (found by
//! [`crate::video::cut_detection`] and corrected by the user); [`Shots`] answers which shot a
//! frame is in, and [`keyed_from`] says, for every frame, which key-frames of its own shot its
//! camera and pose come from: the key-frame itself, the two around it, or the nearest one of
//! its shot held before the shot's first or after its last key-frame. A shot without any
//! key-frame holds the nearest key-frame of the clip (it is not reconstructed: the user is
//! told, see [`Shots::shots_without`]).

use std::ops::Range;

use crate::project::Project;

/// The shots of a clip of `frame_count` frames.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Shots {
    /// The first frame of every shot after the first, increasing, each in `1..frame_count`.
    cuts: Vec<u64>,
    frame_count: u64,
}

impl Shots {
    /// The shots of a clip of `frame_count` frames cut at `cuts` (the first frames of new
    /// shots; sorted here, repeats and frames outside `1..frame_count` dropped).
    pub fn new(cuts: &[u64], frame_count: u64) -> Shots {
        let mut cuts: Vec<u64> = cuts
            .iter()
            .copied()
            .filter(|&c| c > 0 && c < frame_count)
            .collect();
        cuts.sort_unstable();
        cuts.dedup();
        Shots { cuts, frame_count }
    }

    /// One shot: the whole clip.
    pub fn single(frame_count: u64) -> Shots {
        Shots::new(&[], frame_count)
    }

    /// The shots of `project`'s clip (`video.shot_cuts`).
    pub fn of_project(project: &Project, frame_count: u64) -> Shots {
        Shots::new(project.shot_cuts(), frame_count)
    }

    /// The cuts: the first frame of every shot after the first.
    pub fn cuts(&self) -> &[u64] {
        &self.cuts
    }

    /// How many shots.
    pub fn count(&self) -> usize {
        self.cuts.len() + 1
    }

    /// The shot `frame` is in (0 for the first).
    pub fn shot_of(&self, frame: u64) -> usize {
        self.cuts.partition_point(|&c| c <= frame)
    }

    /// The frames of shot `shot`.
    pub fn range(&self, shot: usize) -> Range<u64> {
        let start = if shot == 0 {
            0
        } else {
            self.cuts.get(shot - 1).copied().unwrap_or(self.frame_count)
        };
        let end = self.cuts.get(shot).copied().unwrap_or(self.frame_count);
        start..end
    }

    /// Whether frames `a` and `b` are in the same shot.
    pub fn same_shot(&self, a: u64, b: u64) -> bool {
        self.shot_of(a) == self.shot_of(b)
    }

    /// The shots (their frames) that contain none of the `keyed` frames.
    pub fn shots_without(&self, keyed: &[u64]) -> Vec<Range<u64>> {
        let mut has = vec![false; self.count()];
        for &frame in keyed {
            if frame < self.frame_count {
                has[self.shot_of(frame)] = true;
            }
        }
        (0..self.count())
            .filter(|&shot| !has[shot])
            .map(|shot| self.range(shot))
            .collect()
    }
}

/// Where a frame's value comes from, as indices into the sorted key-frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KeyedFrom {
    /// The frame is that key-frame.
    Key(usize),
    /// A fraction of the way from the first to the second key-frame (same shot).
    Between(usize, usize, f64),
    /// Held from that key-frame: before the first or after the last key-frame of its shot,
    /// or, in a shot without key-frames, the nearest key-frame of the clip.
    Held(usize),
}

/// For every frame of `shots`' clip, where its value comes from among the sorted, distinct
/// `keyed` frames (empty when there are none).
pub fn keyed_from(keyed: &[u64], shots: &Shots) -> Vec<KeyedFrom> {
    if keyed.is_empty() {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(shots.frame_count as usize);
    let mut next = 0usize;
    for frame in 0..shots.frame_count {
        while next < keyed.len() && keyed[next] < frame {
            next += 1;
        }
        if keyed.get(next) == Some(&frame) {
            out.push(KeyedFrom::Key(next));
            continue;
        }
        let before = next.checked_sub(1);
        let after = (next < keyed.len()).then_some(next);
        let in_shot = |i: &usize| shots.same_shot(keyed[*i], frame);
        let from = match (before.filter(in_shot), after.filter(in_shot)) {
            (Some(b), Some(a)) => {
                let s = (frame - keyed[b]) as f64 / (keyed[a] - keyed[b]) as f64;
                KeyedFrom::Between(b, a, s)
            }
            (Some(i), None) | (None, Some(i)) => KeyedFrom::Held(i),
            (None, None) => {
                // A shot without key-frames: the nearest key-frame of the clip.
                let nearest = match (before, after) {
                    (Some(b), Some(a)) if keyed[a] - frame < frame - keyed[b] => a,
                    (Some(b), _) => b,
                    (None, Some(a)) => a,
                    (None, None) => 0,
                };
                KeyedFrom::Held(nearest)
            }
        };
        out.push(from);
    }
    out
}

/// The spans the tracker follows between `keyed` frames (sorted, distinct), none across a
/// cut: `(first frame, last frame, starts on a key-frame, ends on one)`. In each shot with
/// key-frames: from the shot's first frame to its first key-frame (tracked backward only),
/// between its consecutive key-frames, and from its last key-frame to its last frame (forward
/// only). Shots without key-frames have none.
pub fn tracking_spans(keyed: &[u64], shots: &Shots) -> Vec<(u64, u64, bool, bool)> {
    let mut spans = Vec::new();
    for shot in 0..shots.count() {
        let range = shots.range(shot);
        let inside: Vec<u64> = keyed
            .iter()
            .copied()
            .filter(|f| range.contains(f))
            .collect();
        let (Some(&first), Some(&last)) = (inside.first(), inside.last()) else {
            continue;
        };
        if first > range.start {
            spans.push((range.start, first, false, true));
        }
        spans.extend(inside.windows(2).map(|w| (w[0], w[1], true, true)));
        if last + 1 < range.end {
            spans.push((last, range.end - 1, true, false));
        }
    }
    spans
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_know_their_shot() {
        let shots = Shots::new(&[40, 10, 0, 10, 200], 100);
        assert_eq!(
            shots.cuts(),
            [10, 40],
            "sorted, repeats and outsiders dropped"
        );
        assert_eq!(shots.count(), 3);
        assert_eq!(
            (shots.shot_of(0), shots.shot_of(9), shots.shot_of(10)),
            (0, 0, 1)
        );
        assert_eq!(
            (shots.shot_of(39), shots.shot_of(40), shots.shot_of(99)),
            (1, 2, 2)
        );
        assert_eq!(shots.range(0), 0..10);
        assert_eq!(shots.range(1), 10..40);
        assert_eq!(shots.range(2), 40..100);
        assert!(shots.same_shot(10, 39) && !shots.same_shot(9, 10));
        assert_eq!(shots.shots_without(&[5, 50]), vec![10..40]);
    }

    #[test]
    fn nothing_is_interpolated_across_a_cut() {
        // Key-frames 0, 20 | cut at 25 | 30, 50 | cut at 60 | (no key-frame) up to 79.
        let shots = Shots::new(&[25, 60], 80);
        let from = keyed_from(&[0, 20, 30, 50], &shots);
        assert_eq!(from.len(), 80);
        assert_eq!(from[0], KeyedFrom::Key(0));
        assert_eq!(from[10], KeyedFrom::Between(0, 1, 0.5));
        assert_eq!(
            from[24],
            KeyedFrom::Held(1),
            "after the shot's last key-frame"
        );
        assert_eq!(
            from[25],
            KeyedFrom::Held(2),
            "before the shot's first key-frame"
        );
        assert_eq!(from[40], KeyedFrom::Between(2, 3, 0.5));
        assert_eq!(from[59], KeyedFrom::Held(3));
        assert_eq!(from[79], KeyedFrom::Held(3), "a shot without key-frames");
        // Without cuts, 20..30 is interpolated.
        let one = keyed_from(&[0, 20, 30, 50], &Shots::single(80));
        assert_eq!(one[25], KeyedFrom::Between(1, 2, 0.5));
    }

    #[test]
    fn a_shot_without_keyframes_holds_the_nearest_one() {
        let shots = Shots::new(&[10, 20], 30);
        let from = keyed_from(&[5, 25], &shots);
        assert_eq!(from[12], KeyedFrom::Held(0));
        assert_eq!(from[18], KeyedFrom::Held(1));
    }

    #[test]
    fn tracking_spans_stop_at_cuts() {
        let shots = Shots::new(&[25, 60], 80);
        assert_eq!(
            tracking_spans(&[0, 20, 30, 50], &shots),
            vec![
                (0, 20, true, true),
                (20, 24, true, false),
                (25, 30, false, true),
                (30, 50, true, true),
                (50, 59, true, false),
            ]
        );
        assert_eq!(
            tracking_spans(&[5, 20], &Shots::single(30)),
            vec![
                (0, 5, false, true),
                (5, 20, true, true),
                (20, 29, true, false)
            ]
        );
    }
}
