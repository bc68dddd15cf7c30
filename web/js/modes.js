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
