//! A lossy UDP relay between a client and a server: each datagram, by a
//! seeded schedule, is dropped, delayed (and so reordered behind later
//! ones) or duplicated; or everything is dropped once `blackout` is set.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy)]
pub struct Schedule {
    pub drop: f64,
    pub duplicate: f64,
    pub delay: f64,
    pub max_delay_s: f64,
    pub seed: u64,
}

#[derive(Debug, Default)]
pub struct RelayCounts {
    pub forwarded: AtomicU64,
    pub dropped: AtomicU64,
    pub duplicated: AtomicU64,
    pub delayed: AtomicU64,
}

pub struct Relay {
    pub address: SocketAddr,
    /// Client → server, server → client.
    pub counts: [Arc<RelayCounts>; 2],
    pub blackout: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
}

struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

impl Relay {
    pub fn new(server: SocketAddr, schedule: Schedule) -> Relay {
        let facing_client = UdpSocket::bind("127.0.0.1:0").unwrap();
        let facing_server = UdpSocket::bind("127.0.0.1:0").unwrap();
        facing_server.connect(server).unwrap();
        let client: Arc<Mutex<Option<SocketAddr>>> = Arc::default();
        let stop = Arc::new(AtomicBool::new(false));
        let blackout = Arc::new(AtomicBool::new(false));
        let counts = [Arc::<RelayCounts>::default(), Arc::<RelayCounts>::default()];
        let address = facing_client.local_addr().unwrap();
        let mut threads = Vec::new();
        for direction in 0..2 {
            let (from, to) = if direction == 0 {
                (
                    facing_client.try_clone().unwrap(),
                    facing_server.try_clone().unwrap(),
                )
            } else {
                (
                    facing_server.try_clone().unwrap(),
                    facing_client.try_clone().unwrap(),
                )
            };
            let (client, stop, blackout, counts) = (
                client.clone(),
                stop.clone(),
                blackout.clone(),
                counts[direction].clone(),
            );
            let mut rng = Rng(schedule.seed + direction as u64);
            threads.push(std::thread::spawn(move || {
                let mut pending: Vec<(Instant, Vec<u8>)> = Vec::new();
                let mut buf = vec![0u8; 65_536];
                while !stop.load(Ordering::Relaxed) {
                    let now = Instant::now();
                    let wait = pending
                        .iter()
                        .map(|(at, _)| at.saturating_duration_since(now))
                        .min()
                        .unwrap_or(Duration::from_millis(2))
                        .clamp(Duration::from_micros(50), Duration::from_millis(2));
                    from.set_read_timeout(Some(wait)).unwrap();
                    let received = if direction == 0 {
                        from.recv_from(&mut buf).ok().map(|(n, a)| {
                            *client.lock().unwrap() = Some(a);
                            n
                        })
                    } else {
                        from.recv(&mut buf).ok()
                    };
                    if let Some(n) = received {
                        if blackout.load(Ordering::Relaxed) || rng.uniform() < schedule.drop {
                            counts.dropped.fetch_add(1, Ordering::Relaxed);
                        } else {
                            let copies = if rng.uniform() < schedule.duplicate {
                                counts.duplicated.fetch_add(1, Ordering::Relaxed);
                                2
                            } else {
                                1
                            };
                            for _ in 0..copies {
                                let delay_s = if rng.uniform() < schedule.delay {
                                    counts.delayed.fetch_add(1, Ordering::Relaxed);
                                    rng.uniform() * schedule.max_delay_s
                                } else {
                                    0.0
                                };
                                pending.push((
                                    Instant::now() + Duration::from_secs_f64(delay_s),
                                    buf[..n].to_vec(),
                                ));
                            }
                        }
                    }
                    let now = Instant::now();
                    let mut i = 0;
                    while i < pending.len() {
                        if pending[i].0 <= now {
                            let (_, message) = pending.swap_remove(i);
                            counts.forwarded.fetch_add(1, Ordering::Relaxed);
                            let _ = if direction == 0 {
                                to.send(&message)
                            } else {
                                match *client.lock().unwrap() {
                                    Some(a) => to.send_to(&message, a),
                                    None => Ok(0),
                                }
                            };
                        } else {
                            i += 1;
                        }
                    }
                }
            }));
        }
        Relay {
            address,
            counts,
            blackout,
            stop,
            threads,
        }
    }
}

impl Drop for Relay {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}
