// The three planners of the paper, with their wire names, labels and colours.

export const MODES = ['holonomic', 'nonholonomic', 'hybrid'];

export const MODE_LABEL = {
  holonomic: 'Holonomic',
  nonholonomic: 'Non-holonomic',
  hybrid: 'Hybrid',
};

export const MODE_COLOR = {
  holonomic: '#1f6fd1',
  nonholonomic: '#e07b00',
  hybrid: '#1a9a4b',
};

// A fleet's vehicles, one colour each (after the first, none a mode's), for their start, goal,
// flown path and symbol; the palette repeats beyond eight.
export const VEHICLE_COLOR = ['#1f6fd1', '#d81b60', '#00897b', '#8e24aa', '#f9a825', '#6d4c41', '#00acc1', '#7cb342'];

export const vehicleColour = (i) => VEHICLE_COLOR[i % VEHICLE_COLOR.length];

/** A lone vehicle keeps the page's purple start and green goal; a fleet's wear their colours. */
export const startColour = (i, n) => (n > 1 ? vehicleColour(i) : '#6a1b9a');
export const goalColour = (i, n) => (n > 1 ? vehicleColour(i) : '#14753a');
