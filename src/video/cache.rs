//! A bounded cache of decoded frames, least recently used out first, capped in bytes
//! (1 GiB by default: about 120 frames of 1080p RGBA, or 480 at half width and height).

use std::collections::HashMap;
use std::sync::Arc;

use super::RgbaFrame;

/// The default cap of the frame cache, in bytes.
pub const DEFAULT_CACHE_BYTES: usize = 1 << 30;

/// A cached frame: its index, and the factor its width and height were divided by (1 for
/// the frame at full size).
pub type FrameKey = (u64, u32);

/// Decoded frames by index and reduction.
#[derive(Debug)]
pub struct FrameCache {
    cap_bytes: usize,
    bytes: usize,
    tick: u64,
    frames: HashMap<FrameKey, (Arc<RgbaFrame>, u64)>,
}

impl FrameCache {
    pub fn new(cap_bytes: usize) -> FrameCache {
        FrameCache {
            cap_bytes,
            bytes: 0,
            tick: 0,
            frames: HashMap::new(),
        }
    }

    /// The frame, if cached (it becomes the most recently used).
    pub fn get(&mut self, index: FrameKey) -> Option<Arc<RgbaFrame>> {
        self.tick += 1;
        let tick = self.tick;
        self.frames.get_mut(&index).map(|(frame, used)| {
            *used = tick;
            Arc::clone(frame)
        })
    }

    pub fn contains(&self, index: FrameKey) -> bool {
        self.frames.contains_key(&index)
    }

    /// Adds a frame, evicting the least recently used ones beyond the cap (the newest frame
    /// always stays, even alone over the cap).
    pub fn insert(&mut self, index: FrameKey, frame: Arc<RgbaFrame>) {
        self.tick += 1;
        self.bytes += frame.byte_size();
        if let Some((old, _)) = self.frames.insert(index, (frame, self.tick)) {
            self.bytes -= old.byte_size();
        }
        while self.bytes > self.cap_bytes && self.frames.len() > 1 {
            let oldest = self
                .frames
                .iter()
                .filter(|(i, _)| **i != index)
                .min_by_key(|(_, (_, used))| *used)
                .map(|(i, _)| *i);
            let Some(oldest) = oldest else { break };
            if let Some((old, _)) = self.frames.remove(&oldest) {
                self.bytes -= old.byte_size();
            }
        }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.bytes
    }

    pub fn len(&self) -> usize {
        self.frames.len()
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(bytes: usize) -> Arc<RgbaFrame> {
        Arc::new(RgbaFrame {
            width: 1,
            height: (bytes / 4) as u32,
            pixels: vec![0; bytes],
        })
    }

    #[test]
    fn the_least_recently_used_frame_goes_first_and_the_cap_holds() {
        let mut cache = FrameCache::new(300);
        cache.insert((0, 1), frame(100));
        cache.insert((1, 1), frame(100));
        cache.insert((2, 1), frame(100));
        assert!(cache.get((0, 1)).is_some()); // 1 is now the oldest
        cache.insert((3, 1), frame(100));
        assert!(!cache.contains((1, 1)));
        assert!(cache.contains((0, 1)) && cache.contains((2, 1)) && cache.contains((3, 1)));
        assert_eq!(cache.bytes(), 300);
        // Replacing a frame does not count it twice.
        cache.insert((3, 1), frame(100));
        assert_eq!(cache.bytes(), 300);
        // One frame bigger than the cap stays alone.
        cache.insert((9, 1), frame(1000));
        assert_eq!(cache.len(), 1);
        assert!(cache.contains((9, 1)));
        // The same frame reduced is another entry (here the full one goes, over the cap).
        cache.insert((9, 2), frame(250));
        assert!(cache.contains((9, 2)) && !cache.contains((9, 1)) && !cache.contains((9, 4)));
        assert_eq!(cache.bytes(), 250);
    }
}
