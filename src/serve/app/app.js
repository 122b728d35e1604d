// The kinatlas explorer.
