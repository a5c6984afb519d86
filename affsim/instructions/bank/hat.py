"""Reasoning questions for Hat."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "grasp": (
        Q("I'm greeting an old friend with a polite tip of this hat; where do my fingers take it?",
          "To tip the hat to someone as a greeting, which part do I pinch between my fingers?"),
        Q("Stepping into a church, I remove my hat; which part should I hold to take it off my "
          "head?",
          "Taking the hat off indoors out of respect, where do my fingers hold it?"),
        Q("A gust of wind is about to blow my hat away; which part do I clamp down with my hand?",
          "The wind is trying to steal my hat; where should my hand hold it to keep it on?"),
        Q("Which part of this hat should I pick it up by so the top doesn't get dented?",
          "To pick the hat up from the table without crushing its shape, where should I hold it?"),
        Q("The sun is right in my eyes; which part of the cap do I hold to tilt it lower?",
          "Where on the cap do I tug to angle it down against the afternoon glare?"),
        Q("It's sweltering and I want to fan my face with this hat; which part do I hold?",
          "Using the hat as a fan on a hot day, where should my fingers go?"),
        Q("A robot must hand this hat to a guest; where should its gripper take it?",
          "For a robot passing the hat over to a visitor, which part should it pinch?"),
        Q("I'm turning my baseball cap around backwards; which part do I hold to spin it?",
          "To flip the cap so that it faces the back, where do I take hold of it?"),
        Q("My hands are dirty from gardening; where can I hold the hat without soiling the part my "
          "head touches?",
          "With muddy garden hands, which part of the hat can I hold while keeping the inside "
          "clean?"),
        Q("Bowing on stage, a performer sweeps his hat off with a flourish; which part does he "
          "hold?",
          "A magician doffs his hat to the crowd; where on it are his fingers?"),
    ),
    "wear": (
        Q("Which part of this hat does my head actually go into?",
          "Where does my head fit inside the hat when I put it on?"),
        Q("It's freezing outside; which part of the hat keeps the top of my head warm?",
          "On a bitter cold day, what part of the hat covers my scalp to hold in the heat?"),
        Q("I want to check whether this hat fits; which part should match the size of my head?",
          "To see if the hat is my size, which part needs to fit snugly around my head?"),
        Q("Which part of the hat protects my bald scalp from sunburn at the beach?",
          "At the seaside, what part of the hat shields the top of my bare head from the sun?"),
        Q("I have thick curly hair; which part of this hat has to be roomy enough for it?",
          "With a lot of curly hair, what part of the hat must be big enough to hold it all?"),
        Q("Which part of the hat rests on top of my head when I put it on for a wedding?",
          "Dressing up for a wedding, what part of the hat goes over my head?"),
        Q("A robot is dressing a mannequin; which part of the hat should go over the mannequin's "
          "head?",
          "Where does the mannequin's head go when the robot puts the hat on it?"),
        Q("On a construction site, which part of this hard hat takes a bump so my skull doesn't?",
          "Which part of the hard hat covers my skull to absorb a knock from falling debris?"),
        Q("The hat squeezes my forehead too tightly; which part should I stretch to loosen it?",
          "Where should I stretch the hat when it feels too tight around my forehead?"),
        Q("Which part of the hat gets damp in summer because it's pressed against my head all day?",
          "In hot weather, what part of the hat soaks up moisture from touching my head?"),
    ),
}
