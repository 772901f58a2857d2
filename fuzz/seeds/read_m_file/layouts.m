%{
pidlead compensator, by hand
%}
disp("rms error = 3.25 counts")
a=-0.3 ; b1 = -1.8;b2=0.81 % trailing
K = ...  gain
 2e-2
s = 'it''s'; t = x';
