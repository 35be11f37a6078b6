//! Tests of the event readers.
