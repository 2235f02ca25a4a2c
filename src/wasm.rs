//! The wasm boundary: plain objects in, plain objects out, errors as JS `Error`s.
