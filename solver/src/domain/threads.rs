//! [`ThreadComm`]: domains as threads of one process, over channels, for tests
//! of the distributed step without MPI (and for trying a partition).

use super::Comm;
use crate::exact::{ExactSum, LIMBS};
use std::sync::mpsc::{Receiver, Sender, channel};

/// A message between two domains.
enum Msg {
    Values(Vec<f64>),
    Limbs(Vec<i64>),
    Bytes(Vec<u8>),
}

/// One domain's ends of the channels to every other domain.
pub struct ThreadComm {
    rank: usize,
    to: Vec<Sender<Msg>>,
    from: Vec<Receiver<Msg>>,
}

impl ThreadComm {
    /// `size` connected domains, to be moved one to a thread each.
    pub fn group(size: usize) -> Vec<ThreadComm> {
        // channels[a][b]: a sends to b.
        let mut senders: Vec<Vec<Option<Sender<Msg>>>> = (0..size).map(|_| (0..size).map(|_| None).collect()).collect();
        let mut receivers: Vec<Vec<Option<Receiver<Msg>>>> =
            (0..size).map(|_| (0..size).map(|_| None).collect()).collect();
        for a in 0..size {
            for b in 0..size {
                let (tx, rx) = channel();
                senders[a][b] = Some(tx);
                receivers[b][a] = Some(rx);
            }
        }
        senders
            .into_iter()
            .zip(receivers)
            .enumerate()
            .map(|(rank, (to, from))| ThreadComm {
                rank,
                to: to.into_iter().flatten().collect(),
                from: from.into_iter().flatten().collect(),
            })
            .collect()
    }

    fn send(&self, to: usize, m: Msg) {
        // A domain that hung up has failed already: its own error says why.
        let _ = self.to[to].send(m);
    }

    fn recv(&self, from: usize) -> Msg {
        self.from[from].recv().unwrap_or_else(|_| panic!("domain {from} stopped before domain {}", self.rank))
    }

    /// Every domain's `mine`, in domain order.
    fn all(&self, mine: Msg, clone: impl Fn(&Msg) -> Msg) -> Vec<Msg> {
        for d in (0..self.to.len()).filter(|&d| d != self.rank) {
            self.send(d, clone(&mine));
        }
        let mut mine = Some(mine);
        (0..self.to.len()).map(|d| if d == self.rank { mine.take().expect("once") } else { self.recv(d) }).collect()
    }
}

impl Comm for ThreadComm {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.to.len()
    }

    fn exchange(&mut self, peers: &[u32], send: &[Vec<f64>], recv: &mut [f64], recv_lens: &[usize]) {
        for (&p, s) in peers.iter().zip(send) {
            self.send(p as usize, Msg::Values(s.clone()));
        }
        let mut at = 0;
        for (&p, &len) in peers.iter().zip(recv_lens) {
            match self.recv(p as usize) {
                Msg::Values(v) if v.len() == len => recv[at..at + len].copy_from_slice(&v),
                _ => panic!("domain {p} sent domain {} a halo of the wrong size", self.rank),
            }
            at += len;
        }
    }

    fn sum_exact(&mut self, sums: &mut [&mut ExactSum]) {
        let mut mine: Vec<i64> = Vec::with_capacity(sums.len() * (LIMBS + 1));
        for s in sums.iter() {
            mine.extend_from_slice(&s.limbs());
            mine.push(s.special().to_bits() as i64);
        }
        let all = self.all(Msg::Limbs(mine), |m| match m {
            Msg::Limbs(l) => Msg::Limbs(l.clone()),
            _ => unreachable!(),
        });
        for (i, s) in sums.iter_mut().enumerate() {
            let (mut limbs, mut special) = ([0i64; LIMBS], 0.0);
            for m in &all {
                let Msg::Limbs(l) = m else { panic!("a sum expected") };
                let part = &l[i * (LIMBS + 1)..(i + 1) * (LIMBS + 1)];
                for (a, b) in limbs.iter_mut().zip(part) {
                    *a += b;
                }
                special += f64::from_bits(part[LIMBS] as u64);
            }
            **s = ExactSum::from_limbs(limbs, special);
        }
    }

    fn min(&mut self, values: &mut [f64]) {
        let all = self.all(Msg::Values(values.to_vec()), |m| match m {
            Msg::Values(v) => Msg::Values(v.clone()),
            _ => unreachable!(),
        });
        for m in all {
            let Msg::Values(v) = m else { panic!("a minimum expected") };
            for (a, b) in values.iter_mut().zip(v) {
                *a = a.min(b);
            }
        }
    }

    fn gather(&mut self, bytes: Vec<u8>) -> Vec<Vec<u8>> {
        if self.rank != 0 {
            self.send(0, Msg::Bytes(bytes));
            return Vec::new();
        }
        let mut out = vec![bytes];
        for d in 1..self.to.len() {
            match self.recv(d) {
                Msg::Bytes(b) => out.push(b),
                _ => panic!("domain {d} sent something else than its piece"),
            }
        }
        out
    }

    fn all_gather(&mut self, bytes: Vec<u8>) -> Vec<Vec<u8>> {
        let all = self.all(Msg::Bytes(bytes), |m| match m {
            Msg::Bytes(b) => Msg::Bytes(b.clone()),
            _ => unreachable!(),
        });
        all.into_iter()
            .enumerate()
            .map(|(d, m)| match m {
                Msg::Bytes(b) => b,
                _ => panic!("domain {d} sent something else than its bytes"),
            })
            .collect()
    }
}
