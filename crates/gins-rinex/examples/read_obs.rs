//! Read an observation file and print what it holds, with the reading time; with a satellite and a
//! second of week, print that satellite's record at that epoch.
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: read_obs FILE [SAT SOW]")?;
    let t = std::time::Instant::now();
    let f = gins_rinex::read_obs(&path)?;
    let dt = t.elapsed();
    let n: usize = f.epochs.iter().map(|e| e.sats.len()).sum();
    println!("{path}: {} epochs, {n} satellite records, read in {:.3} s", f.epochs.len(), dt.as_secs_f64());
    if let (Some(sat), Some(sow)) = (args.next(), args.next()) {
        let sow: f64 = sow.parse()?;
        for e in f.epochs.iter().filter(|e| (e.time.sow_s() - sow).abs() < 1e-3) {
            for s in e.sats.iter().filter(|s| s.sat.to_string() == sat) {
                println!("{} {} {:?}", e.time, s.sat, s.values);
            }
        }
    }
    Ok(())
}
