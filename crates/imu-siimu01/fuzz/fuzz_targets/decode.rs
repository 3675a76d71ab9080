//! Fuzz the stream decoder: any bytes, any chunking, time marks anywhere. The first byte picks the chunk
//! size, the second how often a receive-time mark is given. Invariants checked beyond "no panic": every
//! byte is consumed, every good frame is really in the input at its offset, and re-encoding it gives it back.
#![no_main]

use imu_siimu01::{Decoder, FRAME_LEN, Frame};
use ins_core::GpsTime;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 2 {
        return;
    }
    let chunk = (data[0] as usize % 64) + 1;
    let mark_every = data[1] as usize % 8;
    let input = &data[2..];
    let mut dec = Decoder::default();
    let mut t = GpsTime::from_nanos(1_000_000_000_000_000);
    for (i, piece) in input.chunks(chunk).enumerate() {
        let items: Vec<_> = if mark_every != 0 && i % mark_every == 0 {
            t = t.add_nanos(piece[0] as i64 * 1000);
            dec.feed_at(piece, t).collect()
        } else {
            dec.feed(piece).collect()
        };
        for d in items.into_iter().flatten() {
            let o = d.offset as usize;
            assert_eq!(&input[o..o + FRAME_LEN], &d.frame.to_bytes()[..]);
            assert_eq!(Frame::from_bytes(&input[o..]).unwrap(), d.frame);
        }
    }
    let _ = dec.finish();
    assert_eq!(dec.stats().bytes, input.len() as u64);
});
