"""What builds the FMUs (apart from what runs inside them, qauv.fmus.slaves and fmus/native/): the build, the
compiled model code, the FMU cache, the model descriptions and their docs, the list of each FMU's sources, units."""
