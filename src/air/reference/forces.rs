//! (placeholder: the f64 twin of the forces passes)
