"""Reasoning questions for Refrigerator."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "open": (
        Q("I'm thirsty for cold milk; which part of the fridge do I pull first?",
          "To get milk out of the refrigerator, what part do I swing aside to reach it?"),
        Q("The fridge alarm is beeping because it wasn't shut; which part should I push closed?",
          "My refrigerator beeps when it's left ajar; which part do I need to close?"),
        Q("A robot wants to get a soda from the fridge; which part should it tug?",
          "Before a robot can take a can of soda from the refrigerator, what must it tug?"),
        Q("Which part of the fridge needs a child lock so toddlers can't get at the food?",
          "To keep little kids out of the refrigerator, where would a safety latch go?"),
        Q("My hands are full of groceries; which part of the fridge can I hook with my elbow?",
          "Carrying bags of food, what part of the refrigerator could my elbow catch and drag?"),
        Q("Cold air keeps leaking out; which part of the fridge might not be shutting properly?",
          "If the refrigerator lets warm air in, which part is likely not closing tight?"),
        Q("Which part of the fridge do I swing out to grab ice from the freezer section?",
          "To get ice cubes from the freezer, what part of the refrigerator do I swing aside?"),
        Q("Which part of the fridge collects the most fingerprints from everyone reaching for "
          "snacks?",
          "Everyone getting snacks leaves smudges on which part of the refrigerator?"),
        Q("Which part of the refrigerator should I not hold open for long if I want to save power?",
          "To lower my electricity bill, what part of the fridge should not be left ajar?"),
        Q("I'm moving the fridge through a narrow hallway; which part should I tape shut?",
          "Before carrying the refrigerator out, which part must be taped so it won't swing?"),
    ),
    "contain": (
        Q("Where in the fridge should the leftover lasagna go to keep it from spoiling?",
          "To stop the leftover lasagna going bad, which part of the refrigerator does it belong "
          "in?"),
        Q("Which part of the fridge do I clean out when something smells rotten?",
          "A bad smell is coming from the refrigerator; what part should I empty and wipe?"),
        Q("Which part of the refrigerator keeps the milk cold?",
          "Where in the fridge does the milk stay nice and chilled?"),
        Q("Will a whole watermelon fit? That depends on which part of the fridge?",
          "Whether a big watermelon fits is decided by what part of the refrigerator?"),
        Q("A robot is unpacking groceries; which part of the fridge should the yogurt go into?",
          "Putting away the shopping, where in the refrigerator should the robot place the "
          "yogurt?"),
        Q("Before the party starts, where in the fridge do I chill the drinks?",
          "To cool the beverages for tonight's party, which part of the refrigerator do they go "
          "in?"),
        Q("Frost has built up; which part of the refrigerator do I thaw and dry?",
          "Ice is coating the inside of the fridge; what part needs defrosting and drying?"),
        Q("Where in the fridge should raw chicken go so it doesn't drip on other food?",
          "Storing raw meat, which part of the refrigerator keeps it from dripping onto everything "
          "else?"),
        Q("Which part of the fridge keeps my insulin pens at a safe temperature?",
          "Where in the refrigerator should medicine that must stay cool be kept?"),
        Q("During a power cut, which part of the fridge slowly warms up and spoils my food?",
          "If the electricity fails, what part of the refrigerator gradually loses its chill?"),
    ),
}
