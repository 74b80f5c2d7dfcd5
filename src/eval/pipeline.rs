//! The one pipeline driver of every job: chunks are produced (drawn, resolved and evaluated on
//! the backend) on the calling thread, which owns the backend, while a consumer thread folds
//! the previous chunk (aggregates, estimators, CSV rows) in chunk order. At most one chunk
//! waits between them, so memory holds two chunks whatever the run's size, and the host's
//! folding is off the backend's path.

/// What stopped a pipeline: the producer's error, or the consumer's (a write that failed).
#[derive(Debug)]
pub enum Stopped<E> {
    Produce(E),
    Consume(std::io::Error),
}

/// Run `produce` until it yields `None`, handing each chunk to `consume` on its own thread. A
/// producer error ends the run after the consumer has folded what it was given; a consumer
/// error ends it at the next chunk. The producer's error wins when both fail.
pub fn drive<T: Send, E>(
    produce: &mut dyn FnMut() -> Result<Option<T>, E>,
    consume: &mut (dyn FnMut(T) -> std::io::Result<()> + Send),
) -> Result<(), Stopped<E>> {
    std::thread::scope(|scope| {
        let (tx, rx) = std::sync::mpsc::sync_channel::<T>(1);
        let consumer = scope.spawn(move || -> std::io::Result<()> {
            for chunk in rx {
                consume(chunk)?;
            }
            Ok(())
        });
        let produced = (|| -> Result<(), E> {
            while let Some(chunk) = produce()? {
                if tx.send(chunk).is_err() {
                    // The consumer stopped on an error: it is reported below.
                    break;
                }
            }
            Ok(())
        })();
        drop(tx);
        let consumed = consumer.join().expect("the consumer thread does not panic");
        produced.map_err(Stopped::Produce)?;
        consumed.map_err(Stopped::Consume)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_arrive_in_order_and_errors_say_whose() {
        let mut k = 0;
        let mut seen = Vec::new();
        let r: Result<(), Stopped<String>> = drive(
            &mut || {
                k += 1;
                Ok((k <= 5).then_some(k))
            },
            &mut |c| {
                seen.push(c);
                Ok(())
            },
        );
        assert!(r.is_ok());
        assert_eq!(seen, [1, 2, 3, 4, 5]);
        let mut k = 0;
        let r = drive(
            &mut || {
                k += 1;
                if k == 3 {
                    return Err("engine".to_string());
                }
                Ok(Some(k))
            },
            &mut |_| Ok(()),
        );
        assert!(matches!(r, Err(Stopped::Produce(e)) if e == "engine"));
        let r: Result<(), Stopped<String>> = drive(&mut || Ok(Some(1)), &mut |_| {
            Err(std::io::Error::other("disk full"))
        });
        assert!(matches!(r, Err(Stopped::Consume(_))));
    }
}
