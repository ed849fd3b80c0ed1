//! The motion: the turn sampled at frames ([`sample`]), keys placed where playback needs
//! them ([`keying`]), what a glTF sampler shows between keys ([`playback`]), and a turn
//! driven by the reader's hand ([`drag`]).

pub mod drag;
pub mod keying;
pub mod playback;
pub(crate) mod sample;
