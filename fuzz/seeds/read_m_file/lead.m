% lead compensator rms error
disp('rms error = 99.27 counts');
% lead compensator coefficients: D(z) = K (z + b)/(z + a), T = 0.04 s
a = -0.25897;
b = -0.95692;
K = 0.02984;
