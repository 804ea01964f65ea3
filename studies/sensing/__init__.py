"""The sensing loop in process, its study and the navigation filter's consistency study."""
