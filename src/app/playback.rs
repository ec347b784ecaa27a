//! Playback of the clip in the window: at the clip's rate times a speed (slow motion for
//! fast sports movements), once to the end or looping over the current shot. The position is
//! a function of the wall-clock time since the playback (re)started, so a slow frame skips
//! frames instead of slowing the video down.

use std::ops::Range;
use std::time::{Duration, Instant};

/// The speeds offered, as fractions of the clip's rate.
pub const SPEEDS: [f64; 6] = [0.1, 0.25, 0.5, 1.0, 1.5, 2.0];

/// The default speed's index in [`SPEEDS`].
pub const NORMAL_SPEED: usize = 3;

/// A playback under way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Playback {
    pub started: Instant,
    pub from_frame: u64,
    /// Fraction of the clip's rate.
    pub speed: f64,
}

/// Where a playback is at some moment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlaybackStep {
    /// Show this frame; the next one is due after the duration.
    Frame(u64, Duration),
    /// The end of the range was passed while looping: start again at its first frame.
    Restart(u64),
    /// The end of the clip was passed: stop on its last frame.
    End(u64),
}

impl Playback {
    pub fn new(from_frame: u64, speed: f64, now: Instant) -> Playback {
        Playback {
            started: now,
            from_frame,
            speed: if speed.is_finite() && speed > 0.0 {
                speed
            } else {
                1.0
            },
        }
    }

    /// Where the playback is at `now`, for a clip of `fps` whose frames `range` are played
    /// (the current shot when looping, else up to the clip's end).
    pub fn step(&self, fps: f64, range: &Range<u64>, looping: bool, now: Instant) -> PlaybackStep {
        let rate = (fps * self.speed).max(1e-6);
        let elapsed = now.saturating_duration_since(self.started).as_secs_f64();
        let advanced = (elapsed * rate) as u64;
        let frame = self.from_frame.saturating_add(advanced);
        let last = range.end.saturating_sub(1).max(range.start);
        if frame > last {
            return if looping {
                PlaybackStep::Restart(range.start)
            } else {
                PlaybackStep::End(last)
            };
        }
        let next_due = (advanced + 1) as f64 / rate - elapsed;
        PlaybackStep::Frame(frame, Duration::from_secs_f64(next_due.clamp(0.0, 1.0)))
    }
}

/// "0.25×", "1×", "1.5×".
pub fn describe_speed(speed: f64) -> String {
    format!("{speed}×")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_position_follows_the_clock_at_the_chosen_speed() {
        let t0 = Instant::now();
        let normal = Playback::new(10, 1.0, t0);
        let slow = Playback::new(10, 0.25, t0);
        let after = t0 + Duration::from_millis(1000);
        assert_eq!(
            normal.step(60.0, &(0..100), false, after),
            PlaybackStep::Frame(70, Duration::from_secs_f64(1.0 / 60.0))
        );
        let PlaybackStep::Frame(frame, due) = slow.step(60.0, &(0..100), false, after) else {
            panic!("the slow playback ended");
        };
        assert_eq!(frame, 25);
        assert!((due.as_secs_f64() - 1.0 / 15.0).abs() < 1e-6, "{due:?}");
    }

    #[test]
    fn past_the_end_it_stops_on_the_last_frame_or_loops_over_the_range() {
        let t0 = Instant::now();
        let playback = Playback::new(90, 1.0, t0);
        let later = t0 + Duration::from_millis(500);
        assert_eq!(
            playback.step(60.0, &(0..100), false, later),
            PlaybackStep::End(99)
        );
        assert_eq!(
            playback.step(60.0, &(40..100), true, later),
            PlaybackStep::Restart(40)
        );
        // Exactly on the last frame it is still shown.
        let on_last = t0 + Duration::from_secs_f64(9.5 / 60.0);
        assert!(matches!(
            playback.step(60.0, &(0..100), true, on_last),
            PlaybackStep::Frame(99, _)
        ));
    }

    #[test]
    fn absurd_speeds_and_rates_do_not_stall_or_overflow() {
        let t0 = Instant::now();
        assert_eq!(Playback::new(0, f64::NAN, t0).speed, 1.0);
        assert_eq!(Playback::new(0, -2.0, t0).speed, 1.0);
        let playback = Playback::new(u64::MAX - 1, 2.0, t0);
        assert_eq!(
            playback.step(1e9, &(0..u64::MAX), false, t0 + Duration::from_secs(10)),
            PlaybackStep::End(u64::MAX - 1)
        );
        let zero_rate = Playback::new(5, 1.0, t0);
        assert!(matches!(
            zero_rate.step(0.0, &(0..10), false, t0),
            PlaybackStep::Frame(5, _)
        ));
        assert_eq!(describe_speed(SPEEDS[1]), "0.25×");
        assert_eq!(SPEEDS[NORMAL_SPEED], 1.0);
    }
}
