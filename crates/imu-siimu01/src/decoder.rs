//! The streaming decoder: fixed buffer, any chunking, resync by dropping one byte, counter bookkeeping and
//! receive-time tags.

use ins_core::GpsTime;

use crate::Error;
use crate::frame::{Frame, check_body, check_header};
use crate::layout::{FRAME_LEN, HEADER_LEN, SYNC_BYTES};

/// Receive-time marks kept at once. One per byte of a frame plus slack: enough for a caller that marks the
/// time of every byte it receives.
pub const MARK_CAPACITY: usize = 64;

/// Timing of the serial link and the sensor, for the time tags.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DecoderConfig {
    /// The sensor's output interval, ns (10 ms: 100 Hz). Used to turn counter gaps longer than half the
    /// counter's range into frame counts when time tags are present, and by [`crate::Converter`].
    pub interval_ns: i64,
    /// Time on the wire of one byte, ns, to move a receive time from a marked byte to the frame's first
    /// byte. Default: 115 200 baud, 8N1 (10 bits per byte): 86 806 ns.
    pub byte_period_ns: i64,
    /// First-byte time minus the end of the sensor's integration interval, ns (the sensor's output latency,
    /// 0 unless known). `interval_end = first_byte - latency_ns`.
    pub latency_ns: i64,
}

impl Default for DecoderConfig {
    fn default() -> Self {
        Self { interval_ns: 10_000_000, byte_period_ns: 86_806, latency_ns: 0 }
    }
}

/// Where a frame's first-byte time came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TagSource {
    /// A mark at the frame's first byte (the receiver's interrupt on the first byte): exact.
    Exact,
    /// A mark on a later byte of the same frame, moved back by the byte period (a frame's bytes are sent
    /// back to back, so this is exact up to the baud-rate error).
    WithinFrame,
    /// A mark on an earlier byte, moved forward by the byte period: too early by any idle time of the line
    /// between that byte and the frame.
    Extrapolated,
}

/// A frame's receive time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TimeTag {
    /// Receive time of the frame's first byte.
    pub first_byte: GpsTime,
    /// End of the interval the increments cover: `first_byte - latency_ns`.
    pub interval_end: GpsTime,
    /// How `first_byte` was obtained.
    pub source: TagSource,
}

/// A frame's place in the counter sequence.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sequence {
    /// The first frame the decoder has seen.
    First,
    /// The successor of the previous frame.
    Next,
    /// `lost` frames are missing before this one (counter gap, wrap-around included). Gaps of 32 768
    /// frames or more, among them exactly 65 536 (the counter back at the same value) and any multiple of
    /// the counter's range, are resolved by the time tags when both frames have one; without tags they
    /// cannot be told from a duplicate or an out-of-order frame.
    Gap {
        /// Frames missing between the previous frame and this one.
        lost: u64,
    },
    /// Same counter as the previous frame and, if both have time tags, less than half the counter's range
    /// of intervals after it (327 s at 100 Hz): a repeat. The decoder's sequence state does not change.
    Duplicate,
    /// A counter behind the previous frame: a late, reordered frame, or the first frame after a counter
    /// restart, which cannot be told apart until the next frame arrives. The sequence state does not change.
    OutOfOrder {
        /// The counter the decoder expected.
        expected: u16,
    },
    /// A frame behind the sequence that follows the out-of-order frame just before it (1 to 32 767 counts
    /// later): two frames in a row agree on a new counter sequence, so the counter restarted (device reset).
    /// The sequence goes on from here, also when frames are lost right after the restart; frames lost
    /// across the restart itself cannot be known.
    Restart {
        /// The counter the decoder had expected.
        expected: u16,
        /// Frames missing between the out-of-order frame before and this one (counter gap).
        lost: u64,
    },
}

/// One good frame from the stream, with its bookkeeping.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Decoded {
    /// The frame.
    pub frame: Frame,
    /// Stream offset of its first byte.
    pub offset: u64,
    /// Receive time, if a mark was given at or before the frame's last byte.
    pub time: Option<TimeTag>,
    /// Place in the counter sequence.
    pub sequence: Sequence,
    /// True if `time` is earlier than the previous good frame's (a receiver clock step or inconsistent marks).
    pub time_backwards: bool,
}

impl Decoded {
    /// True for a frame that should not be used as a new sample: a duplicate or an out-of-order frame.
    pub fn is_repeat_or_late(&self) -> bool {
        matches!(self.sequence, Sequence::Duplicate | Sequence::OutOfOrder { .. })
    }
}

/// Running totals since the decoder was made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Bytes consumed.
    pub bytes: u64,
    /// Good frames (CRC passed), duplicates and out-of-order included.
    pub frames: u64,
    /// Frames missing according to the counter: the sum of `lost` over [`Sequence::Gap`] and
    /// [`Sequence::Restart`] (frames lost across a restart itself are not known and not counted).
    pub lost_frames: u64,
    /// Frames classed [`Sequence::Duplicate`].
    pub duplicates: u64,
    /// Frames classed [`Sequence::OutOfOrder`] (each restart adds one: its first frame).
    pub out_of_order: u64,
    /// Counter restarts ([`Sequence::Restart`]).
    pub restarts: u64,
    /// Candidates rejected for their CRC.
    pub bad_checksum: u64,
    /// Candidates rejected for their declared length.
    pub bad_length: u64,
    /// Candidates rejected for their version.
    pub unknown_version: u64,
    /// Bytes dropped while searching for sync (garbage and the bytes of rejected candidates).
    pub skipped_bytes: u64,
    /// Frames tagged earlier than the frame before.
    pub time_backwards: u64,
    /// Marks rejected (backwards in time or offset) or dropped because more than [`MARK_CAPACITY`] were pending.
    pub marks_dropped: u64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Mark {
    offset: u64,
    time: GpsTime,
}

/// Streaming decoder. No allocation: a [`FRAME_LEN`]-byte buffer and [`MARK_CAPACITY`] time marks.
///
/// Feed it bytes in any chunking with [`Decoder::feed`] (or [`Decoder::feed_at`], which also gives the
/// receive time of the chunk's first byte). Each call returns an iterator of good frames and typed
/// errors. After a bad header or CRC the decoder drops the candidate's first byte and searches for sync
/// again from the next byte, so a good frame after any damage is never lost. (The one exception is not a
/// decoder choice: two frames that pass the CRC cannot share bytes. If damage makes a frame whole again
/// with a byte of the next frame, e.g. a frame ending in 0xA5 loses that byte and the next sync byte takes
/// its place, the first is returned and the second, short of its sync byte, is counted lost.)
///
/// Lost frames are counted from counter gaps when the next good frame arrives; frames damaged after the
/// last good frame are not counted until one does.
#[derive(Clone, Debug)]
pub struct Decoder {
    config: DecoderConfig,
    buf: [u8; FRAME_LEN],
    fill: usize,
    header_ok: bool,
    consumed: u64,
    marks: [Mark; MARK_CAPACITY],
    mark_start: usize,
    mark_len: usize,
    last_mark: Option<Mark>,
    last_counter: Option<u16>,
    last_time: Option<GpsTime>,
    out_of_order_counter: Option<u16>,
    stats: Stats,
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new(DecoderConfig::default())
    }
}

impl Decoder {
    /// A decoder with the given timing.
    pub fn new(config: DecoderConfig) -> Self {
        Self {
            config,
            buf: [0; FRAME_LEN],
            fill: 0,
            header_ok: false,
            consumed: 0,
            marks: [Mark { offset: 0, time: GpsTime::EPOCH }; MARK_CAPACITY],
            mark_start: 0,
            mark_len: 0,
            last_mark: None,
            last_counter: None,
            last_time: None,
            out_of_order_counter: None,
            stats: Stats::default(),
        }
    }

    /// The timing configuration.
    pub fn config(&self) -> &DecoderConfig {
        &self.config
    }

    /// Running totals.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// Stream offset of the next byte to be fed (bytes consumed so far).
    pub fn position(&self) -> u64 {
        self.consumed
    }

    /// Record the receive time of the byte at stream offset `offset` (a receiver interrupt). Marks must come
    /// in order of offset and time; a later mark for the same offset is ignored. Marks may be given for
    /// bytes not fed yet.
    pub fn mark_time(&mut self, offset: u64, time: GpsTime) -> Result<(), Error> {
        if let Some(last) = self.last_mark {
            if offset < last.offset {
                self.stats.marks_dropped += 1;
                return Err(Error::MarkOutOfOrder { offset, previous_offset: last.offset });
            }
            if time < last.time {
                self.stats.marks_dropped += 1;
                return Err(Error::TimeBackwards { offset, previous: last.time, time });
            }
            if offset == last.offset {
                return Ok(());
            }
        }
        let m = Mark { offset, time };
        self.last_mark = Some(m);
        self.prune_marks();
        if self.mark_len == MARK_CAPACITY {
            self.mark_start = (self.mark_start + 1) % MARK_CAPACITY;
            self.mark_len -= 1;
            self.stats.marks_dropped += 1;
        }
        self.marks[(self.mark_start + self.mark_len) % MARK_CAPACITY] = m;
        self.mark_len += 1;
        Ok(())
    }

    /// Decode `input`. The iterator yields good frames and errors as they complete; bytes of an incomplete
    /// frame at the end are kept for the next call. Iterate it to the end: input left unread when the
    /// iterator is dropped is not consumed (see [`Feed::remaining`]).
    pub fn feed<'a>(&'a mut self, input: &'a [u8]) -> Feed<'a> {
        Feed { decoder: self, input, pending: None }
    }

    /// [`Decoder::feed`] with the receive time of `input[0]`. A mark that goes back in time is ignored and
    /// reported as the first item.
    pub fn feed_at<'a>(&'a mut self, input: &'a [u8], first_byte_time: GpsTime) -> Feed<'a> {
        let pending = if input.is_empty() { None } else { self.mark_time(self.consumed, first_byte_time).err() };
        Feed { decoder: self, input, pending }
    }

    /// End of stream: a started frame still buffered is reported as [`Error::Truncated`] and dropped. The
    /// sequence state is kept (feeding may go on).
    pub fn finish(&mut self) -> Option<Error> {
        if self.fill == 0 {
            return None;
        }
        let e = Error::Truncated { offset: self.consumed - self.fill as u64, have: self.fill, need: FRAME_LEN };
        self.stats.skipped_bytes += self.fill as u64;
        self.fill = 0;
        self.header_ok = false;
        Some(e)
    }

    /// Decode from `input` until one item completes or the input is used up. Returns the bytes consumed and
    /// the item. The building block of [`Feed`], for callers that want to drive the loop themselves.
    pub fn decode_next(&mut self, input: &[u8]) -> (usize, Option<Result<Decoded, Error>>) {
        let mut used = 0;
        loop {
            if self.fill == 0 {
                let rest = &input[used..];
                match rest.iter().position(|&b| b == SYNC_BYTES[0]) {
                    None => {
                        self.skip_input(rest.len());
                        return (input.len(), None);
                    }
                    Some(k) => {
                        self.skip_input(k);
                        used += k;
                    }
                }
            }
            let want = if self.header_ok { FRAME_LEN } else { HEADER_LEN };
            if self.fill < want {
                let take = (want - self.fill).min(input.len() - used);
                self.buf[self.fill..self.fill + take].copy_from_slice(&input[used..used + take]);
                self.fill += take;
                used += take;
                self.consumed += take as u64;
                self.stats.bytes += take as u64;
                if self.fill < want {
                    // The second sync byte can be checked before the whole header is in.
                    if self.fill >= 2 && self.buf[1] != SYNC_BYTES[1] {
                        self.drop_candidate();
                        continue;
                    }
                    return (used, None);
                }
            }
            let start = self.consumed - self.fill as u64;
            if !self.header_ok {
                match check_header(&self.buf[..HEADER_LEN], start) {
                    Ok(()) => {
                        self.header_ok = true;
                        continue;
                    }
                    Err(e) => {
                        self.drop_candidate();
                        match e {
                            Error::NoSync { .. } => continue,
                            Error::UnknownVersion { .. } => self.stats.unknown_version += 1,
                            _ => self.stats.bad_length += 1,
                        }
                        return (used, Some(Err(e)));
                    }
                }
            }
            match check_body(&self.buf, start) {
                Ok(frame) => {
                    self.fill = 0;
                    self.header_ok = false;
                    return (used, Some(Ok(self.accept(frame, start))));
                }
                Err(e) => {
                    self.stats.bad_checksum += 1;
                    self.drop_candidate();
                    return (used, Some(Err(e)));
                }
            }
        }
    }

    #[inline(always)]
    fn skip_input(&mut self, n: usize) {
        self.consumed += n as u64;
        self.stats.bytes += n as u64;
        self.stats.skipped_bytes += n as u64;
    }

    /// Drop the candidate's first byte and move the buffer to the next possible sync byte in it.
    fn drop_candidate(&mut self) {
        let next = self.buf[1..self.fill].iter().position(|&b| b == SYNC_BYTES[0]).map_or(self.fill, |k| k + 1);
        self.buf.copy_within(next..self.fill, 0);
        self.fill -= next;
        self.stats.skipped_bytes += next as u64;
        self.header_ok = false;
    }

    /// Drop marks no frame can need any more: all before the current candidate but the last of them.
    fn prune_marks(&mut self) {
        let start = self.consumed - self.fill as u64;
        while self.mark_len >= 2 && self.marks[(self.mark_start + 1) % MARK_CAPACITY].offset <= start {
            self.mark_start = (self.mark_start + 1) % MARK_CAPACITY;
            self.mark_len -= 1;
        }
    }

    fn tag(&self, start: u64) -> Option<TimeTag> {
        let end = start + FRAME_LEN as u64;
        let bp = self.config.byte_period_ns as i128;
        let mut before: Option<Mark> = None;
        for i in 0..self.mark_len {
            let m = self.marks[(self.mark_start + i) % MARK_CAPACITY];
            if m.offset < start {
                before = Some(m);
                continue;
            }
            if m.offset >= end {
                break;
            }
            let source = if m.offset == start { TagSource::Exact } else { TagSource::WithinFrame };
            return self.make_tag(m.time, -((m.offset - start) as i128) * bp, source);
        }
        before.and_then(|m| self.make_tag(m.time, (start - m.offset) as i128 * bp, TagSource::Extrapolated))
    }

    /// The tag for `mark + shift_ns`; `None` if the arithmetic leaves the range of [`GpsTime`] (only absurd
    /// configurations or marks get there: no input may make the decoder panic).
    fn make_tag(&self, mark: GpsTime, shift_ns: i128, source: TagSource) -> Option<TimeTag> {
        let first = shifted(mark, shift_ns)?;
        let end = shifted(first, -(self.config.latency_ns as i128))?;
        Some(TimeTag { first_byte: first, interval_end: end, source })
    }

    fn accept(&mut self, frame: Frame, start: u64) -> Decoded {
        self.stats.frames += 1;
        let time = self.tag(start);
        self.prune_marks();
        let sequence = match self.last_counter {
            None => Sequence::First,
            Some(last) => {
                let d = frame.counter.wrapping_sub(last);
                let expected = last.wrapping_add(1);
                // The time tags first: a counter back at the same value after 65 536 intervals is a wrap,
                // not a repeat (steps_by_time only answers for more than half the counter's range).
                let restart_step = self
                    .out_of_order_counter
                    .map(|c| frame.counter.wrapping_sub(c))
                    .filter(|s| (1..0x8000).contains(s));
                if let Some(steps) = self.steps_by_time(d, time) {
                    if steps == 1 { Sequence::Next } else { Sequence::Gap { lost: steps - 1 } }
                } else if d == 0 {
                    Sequence::Duplicate
                } else if d == 1 {
                    Sequence::Next
                } else if d < 0x8000 {
                    Sequence::Gap { lost: d as u64 - 1 }
                } else if let Some(step) = restart_step {
                    Sequence::Restart { expected, lost: step as u64 - 1 }
                } else {
                    Sequence::OutOfOrder { expected }
                }
            }
        };
        let mut time_backwards = false;
        match sequence {
            Sequence::Duplicate => self.stats.duplicates += 1,
            Sequence::OutOfOrder { .. } => {
                self.stats.out_of_order += 1;
                self.out_of_order_counter = Some(frame.counter);
            }
            _ => {
                if let Sequence::Gap { lost } | Sequence::Restart { lost, .. } = sequence {
                    self.stats.lost_frames = self.stats.lost_frames.saturating_add(lost);
                }
                if let Sequence::Restart { .. } = sequence {
                    self.stats.restarts += 1;
                }
                self.last_counter = Some(frame.counter);
                self.out_of_order_counter = None;
                if let Some(t) = time {
                    if self.last_time.is_some_and(|p| t.first_byte < p) {
                        time_backwards = true;
                        self.stats.time_backwards += 1;
                    }
                    self.last_time = Some(t.first_byte);
                }
            }
        }
        Decoded { frame, offset: start, time, sequence, time_backwards }
    }

    /// For a counter step `d` that is ambiguous (longer than half the counter's range, or backwards),
    /// the number of intervals the time tags say passed, if they say it is a forward step of more than half
    /// the range: `d + 65536 k` nearest to the elapsed intervals.
    fn steps_by_time(&self, d: u16, time: Option<TimeTag>) -> Option<u64> {
        let (prev, now) = (self.last_time?, time?.first_byte);
        let interval = self.config.interval_ns.max(1);
        let interval = interval as i128;
        let n = (now.as_nanos() as i128 - prev.as_nanos() as i128 + interval / 2).div_euclid(interval);
        if n < 0x8000 {
            return None;
        }
        let k = (n - d as i128 + 0x8000).div_euclid(0x1_0000).max(0);
        u64::try_from(d as i128 + 0x1_0000 * k).ok()
    }
}

fn shifted(t: GpsTime, dns: i128) -> Option<GpsTime> {
    i64::try_from(t.as_nanos() as i128 + dns).ok().map(GpsTime::from_nanos)
}

/// The items of one [`Decoder::feed`] call.
pub struct Feed<'a> {
    decoder: &'a mut Decoder,
    input: &'a [u8],
    pending: Option<Error>,
}

impl Feed<'_> {
    /// The input not consumed yet (empty once the iterator has returned `None`).
    pub fn remaining(&self) -> &[u8] {
        self.input
    }
}

impl Iterator for Feed<'_> {
    type Item = Result<Decoded, Error>;

    #[inline]
    fn next(&mut self) -> Option<Self::Item> {
        if let Some(e) = self.pending.take() {
            return Some(Err(e));
        }
        while !self.input.is_empty() {
            let (used, item) = self.decoder.decode_next(self.input);
            self.input = &self.input[used..];
            if item.is_some() {
                return item;
            }
        }
        None
    }
}
