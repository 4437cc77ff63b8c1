//! Data parallelism: rayon's parallel iterators with the `parallel` feature (the
//! default, native), or the same method names over plain iterators without it
//! (the browser build, which has no threads). The loops are written once; they
//! give bitwise the same numbers either way (fixed chunks, fixed order).

#[cfg(feature = "parallel")]
pub(crate) use rayon::prelude::*;

#[cfg(not(feature = "parallel"))]
pub(crate) use serial::*;

#[cfg(not(feature = "parallel"))]
mod serial {
    /// `par_chunks`/`par_iter` on shared slices, serially.
    pub(crate) trait ParallelSlice<T> {
        fn par_chunks(&self, n: usize) -> std::slice::Chunks<'_, T>;
        fn par_iter(&self) -> std::slice::Iter<'_, T>;
    }

    impl<T> ParallelSlice<T> for [T] {
        fn par_chunks(&self, n: usize) -> std::slice::Chunks<'_, T> {
            self.chunks(n)
        }
        fn par_iter(&self) -> std::slice::Iter<'_, T> {
            self.iter()
        }
    }

    /// `par_chunks_mut`/`par_iter_mut` on mutable slices, serially.
    pub(crate) trait ParallelSliceMut<T> {
        fn par_chunks_mut(&mut self, n: usize) -> std::slice::ChunksMut<'_, T>;
        fn par_iter_mut(&mut self) -> std::slice::IterMut<'_, T>;
    }

    impl<T> ParallelSliceMut<T> for [T] {
        fn par_chunks_mut(&mut self, n: usize) -> std::slice::ChunksMut<'_, T> {
            self.chunks_mut(n)
        }
        fn par_iter_mut(&mut self) -> std::slice::IterMut<'_, T> {
            self.iter_mut()
        }
    }

    /// rayon's extra iterator methods, serially.
    pub(crate) trait SerialIterator: Iterator + Sized {
        fn with_min_len(self, _: usize) -> Self {
            self
        }
        fn for_each_init<S>(self, init: impl FnOnce() -> S, mut op: impl FnMut(&mut S, Self::Item)) {
            let mut s = init();
            for item in self {
                op(&mut s, item);
            }
        }
    }

    impl<I: Iterator> SerialIterator for I {}
}
