//! The CiA 402 master against six simulated drives on the in-process CAN bus, stepped on the
//! mock clock; plus the codecs and the bus-load budget against the numbers of the CANopen
//! CiA 402 notes.

mod util;

mod busload;
mod cli;
mod codecs;
mod faults;
mod power;
mod startup;
