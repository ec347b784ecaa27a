//! Where the views meet in time (spec "several views"): a frame of one view
//! ([`ViewFrame`]) and the clock that puts a view's frames on the first view's
//! ([`ViewClock`]: view frame `f` was taken at `t = f / fps + time_offset_s` seconds of the
//! first view's clock).

use super::types::{MAIN_VIEW, Project};

/// One frame of one view: the view's id ([`MAIN_VIEW`] for the first) and the frame's index
/// in that view's own clip. Key-frames are identified by it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ViewFrame<'a> {
    pub view: &'a str,
    pub frame: u64,
}

impl ViewFrame<'static> {
    /// A frame of the first view.
    pub fn main(frame: u64) -> ViewFrame<'static> {
        ViewFrame {
            view: MAIN_VIEW,
            frame,
        }
    }
}

impl<'a> ViewFrame<'a> {
    pub fn new(view: &'a str, frame: u64) -> ViewFrame<'a> {
        ViewFrame { view, frame }
    }

    /// Whether this is a frame of the first view.
    pub fn is_main_view(&self) -> bool {
        self.view == MAIN_VIEW
    }
}

/// A frame number alone is a frame of the first view.
impl From<u64> for ViewFrame<'static> {
    fn from(frame: u64) -> Self {
        ViewFrame::main(frame)
    }
}

/// A view's frames on the first view's clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewClock {
    /// The view's frame rate and length.
    pub fps: f64,
    pub frame_count: u64,
    /// When the view's frame 0 was taken on the first view's clock, seconds.
    pub time_offset_s: f64,
    /// The first view's frame rate.
    pub main_fps: f64,
}

impl ViewClock {
    /// The clock of view `id` in `project`, once the rates and the view's length are known
    /// (`None` for an unknown view or a rate or length not known yet). The first view's clock
    /// is the identity.
    pub fn of_view(project: &Project, id: &str) -> Option<ViewClock> {
        let main = project.clip().ok()?;
        if id == MAIN_VIEW {
            return Some(ViewClock {
                fps: main.fps,
                frame_count: main.frame_count,
                time_offset_s: 0.0,
                main_fps: main.fps,
            });
        }
        let view = project.view(id)?;
        let video = view.video.as_ref()?;
        let (fps, frame_count) = (video.fps?, video.frame_count?);
        let usable = |rate: f64| rate.is_finite() && rate > 0.0;
        (usable(fps) && usable(main.fps)).then_some(ViewClock {
            fps,
            frame_count,
            time_offset_s: view.time_offset_s.filter(|t| t.is_finite()).unwrap_or(0.0),
            main_fps: main.fps,
        })
    }

    /// The first view's frame nearest to when the view's frame `frame` was taken (it may lie
    /// outside the first view's clip, before it too).
    pub fn main_frame(&self, frame: u64) -> i64 {
        ((frame as f64 / self.fps + self.time_offset_s) * self.main_fps).round() as i64
    }

    /// The view's frame nearest to the first view's frame `main_frame`; `None` when the view
    /// was not filming then (before its first frame or after its last by more than half a
    /// frame).
    pub fn view_frame(&self, main_frame: u64) -> Option<u64> {
        let t = main_frame as f64 / self.main_fps - self.time_offset_s;
        let frame = (t * self.fps).round();
        (frame >= 0.0 && frame < self.frame_count as f64).then_some(frame as u64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clock() -> ViewClock {
        ViewClock {
            fps: 60.0,
            frame_count: 70,
            time_offset_s: 0.2,
            main_fps: 30.0,
        }
    }

    #[test]
    fn a_view_frame_and_its_main_frame_meet_at_the_same_instant() {
        let c = clock();
        // Main frame 6 is 0.2 s: the view's frame 0.
        assert_eq!(c.view_frame(6), Some(0));
        assert_eq!(c.main_frame(0), 6);
        // Main frame 10 is 0.333 s: 0.133 s into the view, its frame 8.
        assert_eq!(c.view_frame(10), Some(8));
        assert_eq!(c.main_frame(8), 10);
        // Every view frame maps back to itself through the main frame when the view is the
        // slower one.
        let slow = ViewClock {
            fps: 15.0,
            frame_count: 20,
            time_offset_s: -0.1,
            main_fps: 30.0,
        };
        for f in 0..20 {
            let main = slow.main_frame(f);
            if main >= 0 {
                assert_eq!(slow.view_frame(main as u64), Some(f), "frame {f}");
            }
        }
    }

    #[test]
    fn before_and_after_the_view_there_is_no_frame() {
        let c = clock();
        assert_eq!(c.view_frame(0), None);
        assert_eq!(c.view_frame(5), None);
        // The view ends at 0.2 + 70/60 = 1.367 s: main frame 41 (1.367 s) is past its last.
        assert_eq!(c.view_frame(40), Some(68));
        assert_eq!(c.view_frame(42), None);
    }

    #[test]
    fn a_number_is_a_frame_of_the_first_view() {
        let at: ViewFrame = 7.into();
        assert!(at.is_main_view());
        assert_eq!(at, ViewFrame::new(MAIN_VIEW, 7));
    }
}
