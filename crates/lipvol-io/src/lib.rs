//! File formats for lipvol volumes (see module docs).
