//! Examples of urt-dobc used as a library: see the `[[example]]` targets of this package.
